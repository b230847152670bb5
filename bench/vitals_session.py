"""A device-testing session on hemo_node, recorded: the figure docs/vitals_session.png.

What a bench test of a patient monitor does with the virtual patient: start ``hemo_node`` for
bed 1 (``/bed1``, ``config/cases/default.yaml``: a prescribed inflow) with an MCAP log; a
stand-in "device under test" (this script) listens to the per-beat vitals as a monitor
would; the operator changes the patient through the live parameters: vasoconstriction
(``resistance_scale`` 2.0), then tachycardia (``heart_rate_scale`` 1.5), then a weaker
heart (``flow_scale`` 0.6). Afterwards ``hemo-sim export`` turns the log into CSV tables
and ``vitals.png``, copied to ``docs/vitals_session.png``.

To be quick the node runs as fast as it computes (``realtime:=false``, about 10x real time
here) and the operator acts on ``/clock``; a real session runs in real time with the same
topics and parameters. Times are simulated seconds after the patient went live.

Run: ``.venv/bin/python bench/vitals_session.py [--out docs/vitals_session.png]`` (~15 s).
By default everything goes to a scratch folder (``$TMPDIR/hemo_vitals_session``); ``make docs``
passes ``--out docs/vitals_session.png``.
"""
import argparse
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test')]

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from hemo_ros.io.export import export_mcap  # noqa: E402
from hemo_ros.ros import messages, qos  # noqa: E402
from hemo_ros.units import MMHG  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values  # noqa: E402

# (simulated s after going live, parameter, value): the operator's actions
ACTIONS = ((10.0, 'resistance_scale', 2.0), (25.0, 'heart_rate_scale', 1.5),
           (40.0, 'flow_scale', 0.6))
CASE = REPO / 'config' / 'cases' / 'default.yaml'   # a prescribed inflow: flow_scale acts
DURATION = 55.0                       # simulated s after going live


def live_time(listener: Listener) -> float:
    """Simulated seconds since the patient went live (its first /clock), or -1 before."""
    clock = listener.messages('/clock')
    if not clock:
        return -1.0
    return (messages.stamp_ns(clock[-1][1].clock) - messages.stamp_ns(clock[0][1].clock)) * 1e-9


def finished(listener: Listener) -> bool:
    """True once the node reports that it reached max_sim_time."""
    msgs = [m for _, m in listener.messages('/diagnostics')
            if m.status and m.status[0].name == '/bed1/hemo_node: solver']
    return bool(msgs) and diagnostics_values(msgs[-1]).get('finished') == 'True'


def monitor_line(listener: Listener) -> str:
    """What the device under test shows: the last beat's vitals at the aortic probe."""
    def last(topic, attr='data'):
        msgs = listener.messages(f'/bed1/{topic}')
        return getattr(msgs[-1][1], attr) if msgs else float('nan')
    sys_, dia, mean = (last(f'probes/aorta_mid/{k}', 'fluid_pressure') / MMHG
                       for k in ('systolic', 'diastolic', 'mean'))
    return (f'HR {60 * last("vitals/heart_rate"):5.1f}/min  ABP {sys_:5.1f}/{dia:5.1f} '
            f'({mean:5.1f}) mmHg  SV {1e6 * last("vitals/stroke_volume"):5.2f} ml  '
            f'CO {6e4 * last("vitals/cardiac_output"):5.3f} l/min')


def run_session(mcap: Path, log: Path) -> None:
    """Start /bed1, apply ACTIONS at their simulated times, stop after DURATION."""
    listener = Listener('device_under_test')
    for k in ('systolic', 'diastolic', 'mean'):
        listener.subscribe(f'/bed1/probes/aorta_mid/{k}', FluidPressure, qos.reliable_qos(100))
    for k in ('heart_rate', 'stroke_volume', 'cardiac_output'):
        listener.subscribe(f'/bed1/vitals/{k}', Float64, qos.reliable_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    listener.subscribe('/clock', Clock, qos.reliable_qos(1000))
    node = NodeProcess({'case': str(CASE), 'realtime': False, 'max_sim_time': DURATION,
                        'mcap_path': str(mcap),
                        'start_delay_s': 3.0}, log,
                       extra_args=['--ros-args', '-r', '__ns:=/bed1'])
    try:
        listener.wait_for(lambda: live_time(listener) >= 0.0, 60, 'the patient to go live')
        print('patient live; the device under test shows, once per beat:')
        pending, shown = list(ACTIONS), 0
        while not finished(listener):
            if pending and live_time(listener) >= pending[0][0]:
                t, name, value = pending.pop(0)
                res = listener.set_parameters('bed1/hemo_node', {name: value})
                assert res[0].successful, res[0].reason
                print(f'  t = {live_time(listener):5.1f} s: operator sets {name} = {value}')
            n = len(listener.messages('/bed1/vitals/heart_rate'))
            if n > shown:
                shown = n
                print(f'  beat {n:3d}: {monitor_line(listener)}')
            time.sleep(0.01)
    finally:
        code = node.stop()
        listener.close()
    assert code == 0, node.output()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    scratch = Path(tempfile.gettempdir()) / 'hemo_vitals_session'
    ap.add_argument('--out', default=str(scratch / 'vitals_session.png'),
                    help='PNG to write (default: the scratch folder)')
    ap.add_argument('--results', default=str(scratch),
                    help='folder for the log and its export (default: a scratch folder)')
    args = ap.parse_args()
    # a private ROS domain on this machine only (the node inherits it)
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    results = Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    mcap = results / 'session.mcap'
    run_session(mcap, results / 'node.log')
    written = export_mcap(mcap, results)
    png = next(p for p in written if p.name == 'vitals.png')
    shutil.copy(png, args.out)
    print(f'wrote {mcap}, {len(written)} exported files in {results}, and {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
