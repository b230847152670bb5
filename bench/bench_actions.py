"""Benchmark of hemo_node under a flood of ``scenario/action`` messages (issue 26).

Starts the node on its default case (or ``--case``), waits until it publishes, then sends
valid actions, alternately ``{"resistance": 1.0}`` and ``{"resistance": 1.01}``, at
``--rate`` per second for ``--seconds`` (absolute send times, reliable publisher with a deep
history). Once the node's counters stop moving it prints what was sent and what the node
counted on ``/diagnostics``: received, applied, rejected, dropped, still waiting, and the
messages lost unseen (sent - received), with the real-time factor and the share of late
steps over the sending window (between two ``/diagnostics`` reports).

Run: ``.venv/bin/python bench/bench_actions.py [--rate 1000] [--seconds 60] [--case PATH]``.
"""
import argparse
import os
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test'), str(REPO / 'bench')]

from bench_node import diagnostics_snapshot, node_figures  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.ros.node import resolve_case, topic_token  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values  # noqa: E402

ACTIONS = ('{"resistance": 1.0}', '{"resistance": 1.01}')
COUNTERS = ('scenario_actions_received', 'scenario_actions_applied', 'rejected_scenario_action',
            'dropped_scenario_action', 'scenario_actions_waiting')


def send(pub, rate, seconds):
    """Publish ``rate * seconds`` actions at absolute times ``k / rate``; returns the count."""
    n = round(rate * seconds)
    t0 = time.monotonic()
    for k in range(n):
        pub.publish(String(data=ACTIONS[k % 2]))
        pause = t0 + (k + 1) / rate - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    return n


def settled_counters(listener, pid, timeout=30.0):
    """The action counters of /diagnostics once two reports in a row agree."""
    last, end = None, time.monotonic() + timeout
    while time.monotonic() < end:
        _, values, _ = diagnostics_snapshot(listener, pid)
        now = {k: int(values[k]) for k in COUNTERS}
        if now == last and now['scenario_actions_waiting'] == 0:
            return now
        last = now
    return last


def run(case_path, rate, seconds):
    """Start the node, flood it, return (sent, counters, figures over the sending window)."""
    listener = Listener('hemo_bench_actions')
    probe = load_case(case_path).probes[0].name
    probe_topic = f'probes/{topic_token(probe)}/pressure'
    listener.subscribe(probe_topic, FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(String, 'scenario/action',
                                         qos.reliable_qos(round(2 * rate)))
    log = Path(os.environ.get('TMPDIR', '/tmp')) / f'bench_actions_{os.getpid()}.log'
    node = NodeProcess({'case': str(case_path)}, log)
    try:
        listener.wait_for(lambda: len(listener.messages(probe_topic)) > 50, 120,
                          'the node to publish')
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 10, 'its subscription')
        first = diagnostics_snapshot(listener, node.proc.pid)
        sent = send(pub, rate, seconds)
        last = diagnostics_snapshot(listener, node.proc.pid)
        counters = settled_counters(listener, node.proc.pid)
        status = diagnostics_values(listener.messages('/diagnostics')[-1][1])
    finally:
        code = node.stop()
        listener.close()
    if code != 0:
        raise SystemExit(f'the node exited {code}; its output is in {log}')
    return sent, counters, node_figures(first, last), status


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--case', default='', help='case file (default: the shipped default)')
    parser.add_argument('--rate', type=float, default=1000.0, help='actions per second')
    parser.add_argument('--seconds', type=float, default=60.0, help='sending time [s]')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    case_path = resolve_case(args.case)
    load0 = os.getloadavg()[0]
    sent, c, fig, _ = run(case_path, args.rate, args.seconds)
    received = c['scenario_actions_received']
    print(f'case {case_path.name}: {sent} actions sent at {args.rate:g}/s for '
          f'{args.seconds:g} s (load average {load0:.2f} -> {os.getloadavg()[0]:.2f})')
    print(f'received {received}, applied {c["scenario_actions_applied"]}, '
          f'rejected {c["rejected_scenario_action"]}, dropped {c["dropped_scenario_action"]}, '
          f'waiting {c["scenario_actions_waiting"]}; lost unseen (sent - received) '
          f'{sent - received}')
    print(f'over the sending window: real-time factor {fig["rtf"]:.3f}, late steps '
          f'{fig["late"]} of {fig["steps"]} ({fig["late_pct"]:.2f} %)')


if __name__ == '__main__':
    main()
