"""Per-message cost of hemo_node's publishing path, in this process (CPU time, microseconds).

For ADAN56-sized segment arrays (``--sizes``, nodes per array) and a probe message, prints:

1. building the message object (``messages.node_array``) and ``serialize_message`` on it,
   against the numpy CDR encoder (``hemo_ros.io.cdr``) that the node uses;
2. ``Publisher.publish`` of the CDR bytes with no subscriber (the DDS write; with a subscriber
   in another process it costs more, see ``bench/bench_node.py``);
3. ``McapLogger.write`` of the same bytes.

Run: ``.venv/bin/python bench/bench_publish.py [--sizes 9 21 41] [--repeats 2000]``.
"""
import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import rclpy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from hemo_ros.io import cdr  # noqa: E402
from hemo_ros.io.mcap_log import McapLogger  # noqa: E402
from hemo_ros.ros import messages, qos  # noqa: E402


def cpu_us(fn, repeats):
    """CPU microseconds per call of ``fn`` (mean over ``repeats`` calls)."""
    t0 = time.process_time()
    for _ in range(repeats):
        fn()
    return 1e6 * (time.process_time() - t0) / repeats


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--sizes', nargs='+', type=int, default=[9, 21, 41])
    ap.add_argument('--repeats', type=int, default=2000)
    args = ap.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rclpy.init()
    node = rclpy.create_node('hemo_bench_publish')
    pub = node.create_publisher(Float64MultiArray, 'bench/array', qos.sensor_qos(10))
    n = args.repeats
    print(f'CPU microseconds per message (mean of {n}); load average {os.getloadavg()[0]:.2f}')
    with tempfile.TemporaryDirectory() as tmp:
        log = McapLogger(Path(tmp) / 'bench.mcap')
        log.add_channel('bench/array', 'std_msgs/msg/Float64MultiArray')
        for size in args.sizes:
            v = np.random.default_rng(size).normal(1.2e4, 3e3, size)
            data = cdr.node_array(v)
            rclpy_us = cpu_us(lambda: serialize_message(messages.node_array(v)), n)
            print(f'node array, {size} nodes: message + serialize_message {rclpy_us:.1f}, '
                  f'cdr.node_array {cpu_us(lambda: cdr.node_array(v), n):.1f}, '
                  f'publish {cpu_us(lambda: pub.publish(data), n):.1f}, MCAP write '
                  f"{cpu_us(lambda: log.write('bench/array', _ARRAY, data, 1), n):.1f}")
        log.close()
    rclpy_us = cpu_us(lambda: serialize_message(messages.fluid_pressure(1.2e4, 10**18, 'probe')),
                      n)
    print(f'probe pressure: message + serialize_message {rclpy_us:.1f}, cdr.fluid_pressure '
          f"{cpu_us(lambda: cdr.fluid_pressure(1.2e4, 10**18, 'probe'), n):.1f}")
    node.destroy_node()
    rclpy.shutdown()


_ARRAY = 'std_msgs/msg/Float64MultiArray'

if __name__ == '__main__':
    main()
