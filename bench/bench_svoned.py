"""SimVascular's svOneDSolver (C++) against hemo_ros on svOneDSolver's own deck, whole process.

The deck is svOneDSolver's regression case ``svOneD_bifurcation_RCR.in`` (Xiao et al. 2014
aortic bifurcation, Olufsen wall, RCR outlets, cgs; ../shared/reference/xiao2014_svOneDSolver,
the same as tests/cases/bifurcation_RCR.in in svOneDSolver's source). A copy with the number
of steps on its SOLVEROPTIONS card raised to ``--beats`` beats (default 20: 20 000 steps of
1.087 ms) is written to a temporary folder, and both programs are run on it as a user runs
them, each a fresh process timed from start to exit:

* ``OneDSolver DECK`` (its text output, the ``*_pressure.dat`` ... files, in the run folder);
* ``hemo-sim run CASE --cycles BEATS --out X.csv --probe inlet=SEG@0``, where CASE came from
  ``hemo-sim import-svoned DECK -o CASE`` (timed once, separately). One untimed 1-beat run
  first fills the compiled-code cache, as any earlier use would have.

The two commands alternate, ``--rounds`` times (default 3); the script prints each time, the
medians (wall clock and CPU = user + sys of the child), the ratio svOneDSolver / hemo_ros and
each program's real-time factor (simulated seconds / wall seconds). The machine is shared, so
single times are noisy; the medians and the CPU times are the figures to quote.

Same problem: the last beat at the inlet node (svOneDSolver's first node of the inlet
segment, saved every ``saveEvery`` steps; hemo_ros's probe at the same point) must agree in
mean pressure and mean flow within ``--tol`` (default 3 %); the beat's maximum, minimum and
RMS difference (relative to the pulse pressure) are printed too. Exit status 1 when they do
not agree, 0 otherwise, and 0 with build instructions when SVONED_BIN is not set.

Usage: SVONED_BIN=/path/to/OneDSolver .venv/bin/python bench/bench_svoned.py [--beats 20]
       [--rounds 3] [--deck PATH] [--hemo-sim PATH] [--tol 0.03] [--keep DIR]
"""
import argparse
import os
from pathlib import Path
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hemo_ros.case import load_case  # noqa: E402

sys.path.insert(0, str(ROOT / 'bench'))
from tables import write_section  # noqa: E402

DECK = ROOT.parent / 'shared' / 'reference' / 'xiao2014_svOneDSolver' / 'svOneD_bifurcation_RCR.in'
DYN_CM2 = 0.1      # Pa
CM3_S = 1.0e-6     # m^3/s
BUILD = """\
SVONED_BIN is not set, so there is nothing to compare against. This benchmark needs
SimVascular's svOneDSolver (C++). Build it in a scratch folder OUTSIDE this repository
(never commit it), about 2 minutes on 2 cores:

    mkdir -p /tmp/svoned && cd /tmp/svoned
    git clone https://github.com/SimVascular/svOneDSolver.git src
    mkdir -p build && cd build
    cmake -DCMAKE_BUILD_TYPE=Release ../src
    make -j2

(default options: the built-in skyline solver, no SuperLU, no Python interface). The program
is build/bin/OneDSolver; then run

    SVONED_BIN=/tmp/svoned/build/bin/OneDSolver .venv/bin/python bench/bench_svoned.py
"""


def cpu_model() -> str:
    """The CPU model from ``lscpu`` (or /proc/cpuinfo), with the core count."""
    try:
        out = subprocess.run(['lscpu'], capture_output=True, text=True, check=True).stdout
        lines = out.splitlines()
    except (OSError, subprocess.CalledProcessError):
        lines = Path('/proc/cpuinfo').read_text().splitlines()
    model = next((ln.split(':', 1)[1].strip() for ln in lines
                  if ln.lower().startswith('model name')), 'unknown CPU')
    return f'{model}, {os.cpu_count()} logical CPUs'


def read_deck(path: Path) -> dict:
    """MODEL name, SOLVEROPTIONS fields and the inlet table's period of an svOneDSolver deck."""
    lines = path.read_text().splitlines()
    tables: dict[str, list[float]] = {}
    name, current, out = None, None, {}
    for n, line in enumerate(lines):
        tok = line.replace(',', ' ').split()
        if not tok or tok[0].startswith('#'):
            continue
        if current is not None:
            if tok[0] == 'ENDDATATABLE':
                current = None
            else:
                tables[current].append(float(tok[0]))
        elif tok[0] == 'DATATABLE':
            current = tok[1]
            tables[current] = []
        elif tok[0] == 'MODEL':
            name = tok[1]
        elif tok[0] == 'SOLVEROPTIONS':
            out.update(line=n, dt=float(tok[1]), save=int(tok[2]), steps=int(tok[3]),
                       inlet=tok[5])
    if name is None or 'line' not in out:
        raise SystemExit(f'{path}: no MODEL or SOLVEROPTIONS card; is it an svOneDSolver deck?')
    out.update(model=name, lines=lines, period=tables[out['inlet']][-1])
    out['per_beat'] = round(out['period'] / out['dt'])
    return out


def stretched_deck(deck: dict, beats: int, path: Path) -> int:
    """Write the deck with ``beats`` beats of steps to ``path``; the number of steps."""
    steps = beats * deck['per_beat']
    lines = list(deck['lines'])
    tok = lines[deck['line']].split()
    tok[3] = str(steps)
    lines[deck['line']] = ' '.join(tok)
    path.write_text('\n'.join(lines) + '\n')
    return steps


def timed(cmd: list[str], cwd: Path, log: Path) -> tuple[float, float]:
    """Run ``cmd`` in ``cwd`` (output to ``log``): wall and CPU (user + sys) seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with open(log, 'w') as f:
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT).returncode
        wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if rc != 0:
        tail = ''.join(log.read_text().splitlines(keepends=True)[-20:])
        raise SystemExit(f'{" ".join(cmd)} failed with status {rc}; end of {log}:\n{tail}')
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def last_beat_svoned(run: Path, deck: dict, segment: str, steps: int) -> np.ndarray:
    """(t in beat, p [Pa], q [m^3/s]) at the first node of ``segment`` over the last beat."""
    p = np.loadtxt(run / f'{deck["model"]}{segment}_pressure.dat', ndmin=2)[0] * DYN_CM2
    q = np.loadtxt(run / f'{deck["model"]}{segment}_flow.dat', ndmin=2)[0] * CM3_S
    step = np.arange(p.size) * deck['save']            # column j: step j * saveEvery
    first = steps - deck['per_beat']
    keep = (step >= first) & (step < steps)
    return np.column_stack([(step[keep] - first) * deck['dt'], p[keep], q[keep]])


def agreement(sv: np.ndarray, hemo_csv: Path, tol: float) -> bool:
    """Print the last-beat inlet figures of both and whether means agree within ``tol``."""
    hemo = np.loadtxt(hemo_csv, delimiter=',', skiprows=1, ndmin=2)[:, :3]
    p_at = np.interp(sv[:, 0], hemo[:, 0], hemo[:, 1])
    rms = np.sqrt(np.mean((p_at - sv[:, 1]) ** 2)) / np.ptp(sv[:, 1])
    rows = (('mean pressure [Pa]', sv[:, 1].mean(), hemo[:, 1].mean(), True),
            ('max pressure [Pa]', sv[:, 1].max(), hemo[:, 1].max(), False),
            ('min pressure [Pa]', sv[:, 1].min(), hemo[:, 1].min(), False),
            ('mean flow [ml/s]', sv[:, 2].mean() / CM3_S, hemo[:, 2].mean() / CM3_S, True))
    print(f'\nSame problem? Last beat at the inlet (svOneDSolver every {sv[1, 0] * 1e3:.4g} ms, '
          f'hemo_ros every step):')
    print(f'  {"":20s} {"svOneDSolver":>13s} {"hemo_ros":>13s} {"difference":>11s}')
    ok = True
    for label, a, b, checked in rows:
        rel = (b - a) / abs(a)
        ok &= not checked or abs(rel) <= tol
        mark = f'  (limit {tol:.0%})' if checked else ''
        print(f'  {label:20s} {a:13.6g} {b:13.6g} {rel:+10.2%}{mark}')
    print(f'  RMS pressure difference over the beat: {rms:.2%} of the pulse pressure')
    print('  -> the two solve the same problem (means within the limit).' if ok else
          '  -> DISAGREE: the timing below does not compare like with like (the two start '
          'from different initial states: with few --beats the start-up transient remains).')
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--beats', type=int, default=20, help='beats to simulate (20)')
    ap.add_argument('--rounds', type=int, default=3, help='alternating rounds (3)')
    ap.add_argument('--deck', type=Path, default=DECK, help='svOneDSolver deck (.in)')
    ap.add_argument('--hemo-sim', default=None,
                    help='hemo-sim executable (default: .venv/bin/hemo-sim, else on PATH)')
    ap.add_argument('--tol', type=float, default=0.03,
                    help='relative limit on the mean inlet pressure and flow (0.03)')
    ap.add_argument('--markdown', type=Path, default=None,
                    help='write the result into this docs page (docs/benchmarks.md)')
    ap.add_argument('--keep', type=Path, default=None,
                    help='work in this folder and keep it (default: a temporary one)')
    args = ap.parse_args()

    svoned = os.environ.get('SVONED_BIN')
    if not svoned:
        print(BUILD)
        return 0
    if not (os.path.isfile(svoned) and os.access(svoned, os.X_OK)):
        print(f'SVONED_BIN={svoned} is not an executable file.\n\n{BUILD}', file=sys.stderr)
        return 2
    hemo_sim = args.hemo_sim or (str(ROOT / '.venv' / 'bin' / 'hemo-sim')
                                 if (ROOT / '.venv' / 'bin' / 'hemo-sim').exists()
                                 else shutil.which('hemo-sim'))
    if not hemo_sim:
        print('hemo-sim not found: run `make venv` or give --hemo-sim PATH', file=sys.stderr)
        return 2
    if not args.deck.is_file():
        print(f'{args.deck} not found: give --deck PATH (svOneDSolver source: '
              'tests/cases/bifurcation_RCR.in)', file=sys.stderr)
        return 2

    work = args.keep or Path(tempfile.mkdtemp(prefix='bench_svoned_'))
    work.mkdir(parents=True, exist_ok=True)
    try:
        deck = read_deck(args.deck)
        deck_path = work / f'{args.deck.stem}_{args.beats}beats.in'
        steps = stretched_deck(deck, args.beats, deck_path)
        sim_seconds = steps * deck['dt']
        print(f'CPU: {cpu_model()}; load average {os.getloadavg()[0]:.2f} at start')
        print(f'svOneDSolver: {svoned}')
        print(f'hemo-sim:     {hemo_sim}')
        print(f'deck: {args.deck.name} stretched to {args.beats} beats = {steps} steps of '
              f'{deck["dt"]:g} s ({sim_seconds:.4g} s simulated; period {deck["period"]:g} s), '
              f'saved every {deck["save"]} steps; in {work}')

        case = work / 'case.yaml'
        wall, _ = timed([hemo_sim, 'import-svoned', str(deck_path), '-o', str(case)], work,
                        work / 'import.log')
        segment = load_case(case).inlets[0].vessel
        print(f'hemo-sim import-svoned (once, not in the timing): {wall:.2f} s')
        out = work / 'hemo.csv'
        hemo_cmd = [hemo_sim, 'run', str(case), '--cycles', str(args.beats), '--out', str(out),
                    '--probe', f'inlet={segment}@0']
        wall, _ = timed(hemo_cmd[:3] + ['--cycles', '1', '--out', str(work / 'warm.csv')], work,
                        work / 'warm.log')
        print(f'hemo-sim run, 1 beat, warm-up (fills the compiled-code cache if empty): '
              f'{wall:.2f} s')
        svoned_dir = work / 'svoned'
        svoned_dir.mkdir(exist_ok=True)
        svoned_cmd = [svoned, str(deck_path)]
        print(f'\n$ cd {svoned_dir} && {" ".join(svoned_cmd)}\n$ {" ".join(hemo_cmd)}')

        times: dict[str, list[tuple[float, float]]] = {'svOneDSolver': [], 'hemo_ros': []}
        for r in range(args.rounds):
            times['svOneDSolver'].append(timed(svoned_cmd, svoned_dir, work / 'svoned.log'))
            times['hemo_ros'].append(timed(hemo_cmd, work, work / 'hemo.log'))
            print(f'round {r + 1}: svOneDSolver {times["svOneDSolver"][-1][0]:6.2f} s wall '
                  f'({times["svOneDSolver"][-1][1]:6.2f} s CPU), hemo_ros '
                  f'{times["hemo_ros"][-1][0]:6.2f} s wall ({times["hemo_ros"][-1][1]:6.2f} s '
                  f'CPU); load average {os.getloadavg()[0]:.2f}')

        ok = agreement(last_beat_svoned(svoned_dir, deck, segment, steps), out, args.tol)

        med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
               for k, v in times.items()}
        print(f'\nMedian of {args.rounds} rounds, {args.beats} beats ({sim_seconds:.4g} s '
              'simulated), whole process:')
        for k, (w, c) in med.items():
            print(f'  {k:13s} {w:7.2f} s wall {c:7.2f} s CPU   real-time factor '
                  f'{sim_seconds / w:5.2f}x (wall), {sim_seconds / c:5.2f}x (CPU)')
        ratio_w = med['svOneDSolver'][0] / med['hemo_ros'][0]
        ratio_c = med['svOneDSolver'][1] / med['hemo_ros'][1]
        faster = 'hemo_ros' if ratio_w >= 1.0 else 'svOneDSolver'
        print(f'  ratio svOneDSolver / hemo_ros: {ratio_w:.2f} (wall), {ratio_c:.2f} (CPU): '
              f'{faster} is faster')
        if args.markdown:
            rows = [(k, f'{w:.2f}', f'{c:.2f}', f'{sim_seconds / w:.2f}x') for k, (w, c) in
                    med.items()]
            write_section(args.markdown, 'bench_svoned',
                          f'svOneDSolver side by side ({args.deck.name}, {args.beats} beats)',
                          'SVONED_BIN=... bench/bench_svoned.py',
                          ('solver', 'wall [s]', 'CPU [s]', 'real-time factor'), rows,
                          [f'Median of {args.rounds} alternating rounds, whole process; ratio '
                           f'svOneDSolver / hemo_ros {ratio_w:.2f} (wall), {ratio_c:.2f} (CPU).'
                           + ('' if ok else ' The two results DISAGREE (see the output).')])
        return 0 if ok else 1
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
