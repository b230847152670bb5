"""Cost of a time step started straight after a sleep, against one that follows another.

The node's solver thread sleeps between steps when it is ahead of the wall clock. On a virtual
machine the first work after a sleep runs slower (caches, branch predictors and the core's
clock have been given to others), which is why hemo_node steps in bursts (``pacing_lead_s``).
For each sleep length this script steps the case that many times with that sleep before every
step and prints the mean CPU time (``thread_time``) and wall time of the step itself.

Usage: ``.venv/bin/python bench/bench_wakeup.py [--case config/cases/default.yaml]
[--steps 600] [--sleeps-ms 0 0.5 2 4.5]``
"""
import argparse
from pathlib import Path
import sys
import threading
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402


def step_cost(model, sleep_s: float, steps: int) -> tuple[float, float]:
    """Mean (CPU, wall) seconds of one step, each step preceded by a sleep of ``sleep_s``."""
    pause = threading.Event()
    cpu = wall = 0.0
    for _ in range(steps):
        if sleep_s > 0.0:
            pause.wait(sleep_s)
        c0, w0 = time.thread_time(), time.perf_counter()
        model.step()
        cpu += time.thread_time() - c0
        wall += time.perf_counter() - w0
    return cpu / steps, wall / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--case', default=str(ROOT / 'config' / 'cases' / 'default.yaml'))
    ap.add_argument('--steps', type=int, default=600)
    ap.add_argument('--sleeps-ms', nargs='+', type=float, default=[0.0, 0.5, 2.0, 4.5])
    args = ap.parse_args()
    model = build_model(load_case(args.case))
    for _ in range(200):                     # past the cold start and the first cache loads
        model.step()
    print(f'{Path(args.case).name}, dt {model.dt:g} s, {args.steps} steps per row')
    for ms in args.sleeps_ms:
        cpu, wall = step_cost(model, ms * 1e-3, args.steps)
        print(f'sleep {ms:4.1f} ms before each step: step CPU {cpu * 1e6:6.0f} us, '
              f'wall {wall * 1e6:6.0f} us')


if __name__ == '__main__':
    main()
