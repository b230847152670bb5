"""Benchmark of hemo_node on the default case (config/cases/default.yaml).

Prints:
1. real-time headroom: offline compute time per simulated second (solver only), and the node's
   own figure from /diagnostics (stepping + publishing), with its real-time factor and overruns;
2. the publish rate achieved on a probe topic and its jitter (interval std and worst case), and
   the total message rate a listener to every output topic receives (a Python subscriber
   handles about 4000 msg/s);
3. latency from an ``inlet/flow`` message to the first ``segments/<inlet>/flow`` array whose
   inlet node carries that flow.

Run: ``.venv/bin/python bench/bench_node.py [--case PATH] [--seconds S]``.
"""
import argparse
import os
from pathlib import Path
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test')]

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.ros.node import resolve_case, topic_token  # noqa: E402
from hemo_ros.solver.simulation import Simulation  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values  # noqa: E402


def offline_headroom(case_path, sim_seconds=1.0):
    sim = Simulation(load_case(case_path))
    sim.step()                                   # first step: imports, caches
    n = max(1, round(sim_seconds / sim.dt))
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    wall = time.perf_counter() - t0
    return wall / (n * sim.dt), sim


def measure_node(case_path, seconds, sim):
    listener = Listener('hemo_bench')
    inlet_seg = sim.case.inlets[0].vessel if hasattr(sim, 'case') else sim.segment_names[0]
    flow_topic = f'segments/{topic_token(inlet_seg)}/flow'
    all_topics = [f'segments/{topic_token(n)}/{q}' for n in sim.segment_names
                  for q in ('pressure', 'flow')]
    probe_topics = [f'probes/{topic_token(p)}/pressure' for p in sim.probe_names]
    for topic in all_topics:
        listener.subscribe(topic, Float64MultiArray, qos.sensor_qos(100))
    for topic in probe_topics:
        listener.subscribe(topic, FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(Float64, 'inlet/flow', qos.reliable_qos())
    log = Path(os.environ.get('TMPDIR', '/tmp')) / f'bench_node_{os.getpid()}.log'
    node = NodeProcess({'case': str(case_path)}, log)
    try:
        listener.wait_for(lambda: len(listener.messages(probe_topics[0])) > 50, 60,
                          'the node to publish')
        t_start = time.monotonic()
        counts0 = {t: len(listener.messages(t)) for t in all_topics + probe_topics}
        time.sleep(seconds)
        elapsed = time.monotonic() - t_start
        counts = {t: len(listener.messages(t)) - counts0[t] for t in counts0}
        rx = np.array([t for t, _ in listener.messages(probe_topics[0])
                       if t >= t_start])
        latencies = inlet_latency(listener, pub, flow_topic)
        diag = diagnostics_values(listener.messages('/diagnostics')[-1][1])
    finally:
        node.stop()
        listener.close()
    return elapsed, counts, rx, latencies, diag


def inlet_latency(listener, pub, flow_topic, repeats=20):
    """Seconds from publishing inlet/flow to the first array whose node 0 equals it."""
    listener.wait_for(lambda: pub.get_subscription_count() > 0, 10, 'inlet/flow subscription')
    out = []
    for k in range(repeats):
        value = (1.0 + 0.5 * (k % 2)) * 1.0e-4 + k * 1e-7
        n0 = len(listener.messages(flow_topic))
        t_send = time.monotonic()
        pub.publish(Float64(data=value))
        end = t_send + 2.0
        found = None
        while found is None and time.monotonic() < end:
            for t, msg in listener.messages(flow_topic)[n0:]:
                if abs(msg.data[0] - value) <= 1e-12 * value:
                    found = t - t_send
                    break
            time.sleep(0.001)
        out.append(np.nan if found is None else found)
        time.sleep(0.2)            # < inlet_timeout_s: the stream stays in use
    return np.array(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--case', default='', help='case file (default: the shipped default)')
    parser.add_argument('--seconds', type=float, default=10.0, help='measuring time [s]')
    parser.add_argument('--markdown', help='write the table into this page (docs/benchmarks.md)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    case_path = resolve_case(args.case)
    per_sim_s, sim = offline_headroom(case_path)
    print(f'case {case_path.name}: {len(sim.segment_names)} segments, dt = {sim.dt:g} s')
    print(f'offline solver: {per_sim_s:.3f} s compute per simulated s '
          f'(headroom x{1 / per_sim_s:.2f} over real time)')
    elapsed, counts, rx, lat, diag = measure_node(case_path, args.seconds, sim)
    print(f"node (diagnostics): compute {float(diag['compute_s_per_sim_s']):.3f} s per "
          f"simulated s, real-time factor {float(diag['real_time_factor']):.3f}, "
          f"overruns {diag['step_overruns']} of {diag['steps']} steps, "
          f"resyncs {diag['schedule_resyncs']}, Newton iterations mean "
          f"{float(diag['newton_iterations_mean']):.2f}")
    dts = np.diff(rx)
    print(f"probe topic: {len(rx) / elapsed:.2f} Hz received (configured "
          f"{float(diag['publish_rate_hz']):g} Hz); interval mean {1e3 * dts.mean():.2f} ms, "
          f"std {1e3 * dts.std():.2f} ms, min {1e3 * dts.min():.2f} ms, "
          f"max {1e3 * dts.max():.2f} ms")
    total = sum(counts.values()) / elapsed
    print(f'all {len(counts)} output topics: {total:.0f} msg/s received by one Python listener '
          f'(capacity ~4000 msg/s: {"keeps up" if total < 4000 else "saturated"})')
    ok = lat[np.isfinite(lat)]
    if ok.size:
        print(f'inlet/flow -> output latency over {lat.size} samples: median '
              f'{1e3 * np.median(ok):.1f} ms, p90 {1e3 * np.percentile(ok, 90):.1f} ms, '
              f'max {1e3 * ok.max():.1f} ms, missed {int(np.sum(~np.isfinite(lat)))}')
    else:
        print('inlet/flow -> output latency: no output reflected the input within 2 s')
    if args.markdown:
        from tables import write_section
        latency = (f'median {1e3 * np.median(ok):.1f} ms, p90 {1e3 * np.percentile(ok, 90):.1f} '
                   f'ms, max {1e3 * ok.max():.1f} ms' if ok.size else 'no output within 2 s')
        rows = [('case', f'{case_path.name}, {len(sim.segment_names)} segments, dt {sim.dt:g} s'),
                ('offline solver, compute per simulated s', f'{per_sim_s:.3f} s'),
                ('node, compute per simulated s', f"{float(diag['compute_s_per_sim_s']):.3f} s"),
                ('node, real-time factor', f"{float(diag['real_time_factor']):.3f}"),
                ('steps after their deadline', f"{diag['step_overruns']} of {diag['steps']}"),
                ('probe topic rate', f'{len(rx) / elapsed:.2f} Hz (interval std '
                                     f'{1e3 * dts.std():.1f} ms, max {1e3 * dts.max():.0f} ms)'),
                ('all output topics, one Python listener', f'{total:.0f} msg/s'),
                ('inlet/flow -> output latency', latency)]
        write_section(args.markdown, 'bench_node', 'ROS node',
                      f'bench/bench_node.py --seconds {args.seconds:g}'
                      + (f' --case {args.case}' if args.case else ''), ('quantity', 'measured'),
                      rows)


if __name__ == '__main__':
    main()
