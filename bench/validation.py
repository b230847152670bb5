"""Validation report: the Boileau et al. (2015) benchmarks in the paper's own metrics.

Runs the shipped cases to a periodic state and compares them with the reference waveforms
in ``../shared/reference`` in the paper's metrics (eqs 10-13: RMS, MAX, SYS, DIAS of
pressure and flow, at the paper's time alignment; :func:`hemo_ros.validation.boileau_errors`),
beside the six published 1D schemes (DCG, LCG, FEM, FVM, McC, STM; Tables IV, VI, VIII, X
in ``boileau2015_published_tables``). The benchmark's finite-volume solution (FV_*.dat) is
scored by the same code: it reproduces its published column, which checks the metric.
Benchmarks whose reference outputs are withheld from ``../shared`` (upper thoracic aorta,
37-artery in vitro network, ADAN56: the independent checks) get their published values only.

Writes the tables into docs/validation.md and the plots docs/validation_waveforms.png and
docs/validation_rms.png. The same comparisons, with acceptance bounds, are tests:
test_validation_cca.py, test_network_benchmarks.py, test_axisym_carotid.py, test_coupled.py.

    .venv/bin/python bench/validation.py [--coupled] [--markdown docs/validation.md]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'bench'))

import numpy as np  # noqa: E402
from tables import markdown_table, write_section  # noqa: E402

from hemo_ros.axisym.carotid import LENGTH, carotid_vessel, run_cycles  # noqa: E402
from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.importers import import_openbf  # noqa: E402
from hemo_ros.patient import build_model  # noqa: E402
from hemo_ros.patient.runner import run_periodic  # noqa: E402
from hemo_ros.plotting import MMHG, plt, save_figure  # noqa: E402

PERIODIC_TOL = 1e-6   # relative beat-to-beat change that ends each run
from hemo_ros.validation import BOILEAU_LAGS, boileau_errors  # noqa: E402

CASES = ROOT / 'config' / 'cases'
REF = ROOT.parent / 'shared' / 'reference'
TABLES = REF / 'boileau2015_published_tables' / 'boileau2015_tables_IV_VI_VIII_X.json'
METRICS = ('RMS', 'MAX', 'SYS', 'DIAS')
#: site -> (probe of the shipped case, 3D reference file, FV file, key of Table VIII)
CCA = {'mid': ('mid', 'boileau2015_cca/B3D_commoncarotid.txt', 'boileau2015_cca/FV_carotid.dat',
               None)}
IBIF = {'aorta mid': ('aorta_mid', 'boileau2015_ibif/B3D_AortaMid.txt',
                      'boileau2015_ibif/FV_aorta-bif.dat', 'aortaMid'),
        'junction': ('junction', 'boileau2015_ibif/B3D_Junction.txt',
                     'boileau2015_ibif/FV_aorta_bif-bif.dat', 'aortaEnd_Junction'),
        'iliac mid': ('iliac_mid', 'boileau2015_ibif/B3D_IliacMid.txt',
                      'boileau2015_ibif/FV_iliac-bif.dat', 'iliacMid')}
PERIOD = {'common_carotid': 1.1, 'aortic_bifurcation': 1.1}


@dataclasses.dataclass
class Run:
    """One model's last beat at the benchmark sites: site -> (t [s], p [Pa], q [m^3/s])."""

    label: str
    case: str
    waves: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
    beats: object
    wall: float


def _ref(rel: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = np.loadtxt(REF / rel)
    return d[:, 0], d[:, 1] * 1e3, d[:, 2] * 1e-6        # s, kPa -> Pa, ml/s -> m^3/s


def shipped(case_name: str, sites: dict, label: str, dt=None, axisymmetric=(),
            case=None) -> Run:
    """The shipped case ``case_name`` (or ``case``) run to a periodic state (tolerance 1e-6).

    At 1e-4 the scores still depended on the beat the run stopped at by up to 0.02 percentage
    points (seen between two builds whose steps agree to 1e-5 of the pulse); at 1e-6 they do
    not.
    """
    case = load_case(CASES / f'{case_name}.yaml') if case is None else case
    if dt is not None:
        case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=dt))
    if axisymmetric:
        case = dataclasses.replace(case, vessels=tuple(
            dataclasses.replace(v, model='axisymmetric') if v.name in axisymmetric else v
            for v in case.vessels))
    t0 = time.perf_counter()
    res = run_periodic(build_model(case), tol=PERIODIC_TOL, cycles=60)
    waves = {}
    for site, (probe, *_rest) in sites.items():
        v = res.last.values[:, res.probe_names.index(probe)]
        waves[site] = (res.last.t, v[:, 0], v[:, 1])
    return Run(label, case_name, waves, res.cycles, time.perf_counter() - t0)


def openbf_bifurcation():
    """The shipped bifurcation with the walls of openBF_ibif.yaml (before issue 12).

    openBF's R0 / h0 are a zero-pressure rescaling of the benchmark's diastolic radii and
    thicknesses, 12-13 % stiffer in dp/dr: the row shows what that costs.
    """
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    deck = import_openbf(REF / 'boileau2015_ibif' / 'openBF_ibif.yaml')
    return dataclasses.replace(deck, probes=case.probes, solver=case.solver)


def axisymmetric_carotid() -> Run:
    """The axisymmetric carotid of test_axisym_carotid.py (8 x 8 elements, dt = 2 ms)."""
    t0 = time.perf_counter()
    t_in, q_in = np.loadtxt(REF / 'boileau2015_cca' / 'openBF_cca_inlet.dat').T
    out = run_cycles(carotid_vessel(t_in, q_in, n_r=8, n_z=8, dt=2e-3), 6, LENGTH / 2)
    return Run('axisymmetric (8 x 8, 2 ms)', 'common_carotid',
               {'mid': (out['t'], out['p'], out['q'])}, 6, time.perf_counter() - t0)


def published_fv(case_name: str, sites: dict) -> Run:
    """The benchmark's own 1D finite-volume solution (last whole cycle of its run)."""
    period = PERIOD[case_name]
    waves = {}
    for site, (_probe, _b3d, fv, _key) in sites.items():
        d = np.loadtxt(REF / fv)
        n = int(np.floor(d[-1, 0] / period + 1e-9))
        c = d[(d[:, 0] >= (n - 1) * period - 1e-9) & (d[:, 0] < n * period - 1e-9)]
        waves[site] = (c[:, 0] - (n - 1) * period, c[:, 1] * 1e3, c[:, 2] * 1e-6)
    return Run('benchmark FV solution (FV_*.dat)', case_name, waves, '-', 0.0)


def errors(run: Run, sites: dict) -> dict:
    """Site -> {'P': BoileauErrors, 'Q': BoileauErrors} against the 3D reference."""
    out = {}
    for site, (t, p, q) in run.waves.items():
        t_ref, p_ref, q_ref = _ref(sites[site][1])
        lag, period = BOILEAU_LAGS[run.case], PERIOD[run.case]
        out[site] = {'P': boileau_errors(t, p, t_ref, p_ref, period, lag, pressure=True),
                     'Q': boileau_errors(t, q, t_ref, q_ref, period, lag, pressure=False)}
    return out


def published_cell(table: dict, key: str | None, metric: str, quantity: str) -> list[float]:
    """The six schemes' published values [%] of ``metric`` of ``quantity`` at a site."""
    entry = table if key is None else table[key]
    return entry[f'{metric}_{quantity}']


def comparison_rows(runs: list[Run], published: dict) -> list[tuple]:
    """Rows: case, model, site, quantity, then 'ours (published min-max)' per metric."""
    rows = []
    for run in runs:
        sites = CCA if run.case == 'common_carotid' else IBIF
        table = published['TableIV_commonCarotid_vs_3D'] if run.case == 'common_carotid' \
            else published['TableVIII_aorticBifurcation_vs_3D']
        for site, errs in errors(run, sites).items():
            for quantity in ('P', 'Q'):
                cells = []
                for metric, ours in zip(METRICS, errs[quantity].as_percent()):
                    pub = published_cell(table, sites[site][3], metric, quantity)
                    cells.append(f'{ours:.2f} ({min(pub):.2f}-{max(pub):.2f})')
                rows.append((run.case.replace('_', ' '), run.label, site, quantity, *cells,
                             run.beats, f'{run.wall:.0f} s'))
    return rows


def published_only_rows(published: dict) -> list[tuple]:
    """The benchmarks whose reference outputs are withheld: published ranges only."""
    rows = []
    uta = published['TableVI_upperThoracicAorta_vs_3D']
    for q in ('P', 'Q'):
        rows.append(('upper thoracic aorta (vs 3D, Table VI)', 'mid', q,
                     *(f'{min(uta[f"{m}_{q}"]):.2f}-{max(uta[f"{m}_{q}"]):.2f}' for m in METRICS)))
    tx = published['TableX_37artery_vs_invitro']
    cols = tx['column_order']
    for site, schemes in tx['by_site_then_scheme'].items():
        vals = np.array(list(schemes.values()))
        for q in ('P', 'Q'):
            idx = [cols.index(f'{m}_{q}') for m in METRICS]
            rows.append(('37-artery (vs in vitro, Table X)', site, q,
                         *(f'{vals[:, i].min():.2f}-{vals[:, i].max():.2f}' for i in idx)))
    return rows


def plot_waveforms(runs: list[Run], out: Path) -> Path:
    """Pressure and flow at every site: 3D reference, the FV solution and our models."""
    sites = [('common_carotid', s) for s in CCA] + [('aortic_bifurcation', s) for s in IBIF]
    fig, axes = plt.subplots(2, len(sites), figsize=(4.0 * len(sites), 6.0), squeeze=False)
    for j, (case, site) in enumerate(sites):
        table = CCA if case == 'common_carotid' else IBIF
        t_ref, p_ref, q_ref = _ref(table[site][1])
        lag, period = BOILEAU_LAGS[case], PERIOD[case]
        axes[0, j].plot(t_ref, p_ref / MMHG, 'k', lw=2.5, alpha=0.4, label='3D reference')
        axes[1, j].plot(t_ref, q_ref * 1e6, 'k', lw=2.5, alpha=0.4)
        for run in runs:
            if run.case != case or site not in run.waves:
                continue
            t, p, q = run.waves[site]
            tt = np.mod(t - lag, period)
            order = np.argsort(tt)
            axes[0, j].plot(tt[order], p[order] / MMHG, lw=1, label=run.label)
            axes[1, j].plot(tt[order], q[order] * 1e6, lw=1)
        axes[0, j].set_title(f'{case.replace("_", " ")}: {site}', fontsize=9)
        axes[0, j].set_ylabel('pressure [mmHg]')
        axes[1, j].set_ylabel('flow [ml/s]')
        axes[1, j].set_xlabel('t [s] (3D time axis)')
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].legend(fontsize=6, loc='lower center')
    return save_figure(fig, out)


def plot_rms(runs: list[Run], published: dict, out: Path) -> Path:
    """RMS errors of pressure and flow per site: our 1D model beside the six schemes."""
    schemes = published['schemes_order']
    sites, ours = [], []
    for run in runs:
        if run.label.startswith('1D (shipped'):
            table = CCA if run.case == 'common_carotid' else IBIF
            for site, e in errors(run, table).items():
                sites.append((run.case, site, table[site][3]))
                ours.append((e['P'].rms * 100, e['Q'].rms * 100))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    x = np.arange(len(sites))
    width = 0.8 / (len(schemes) + 1)
    for k, quantity in enumerate(('P', 'Q')):
        ax = axes[k]
        for i, name in enumerate(schemes):
            vals = [published_cell(published['TableIV_commonCarotid_vs_3D']
                                   if c == 'common_carotid'
                                   else published['TableVIII_aorticBifurcation_vs_3D'],
                                   key, 'RMS', quantity)[i] for c, _s, key in sites]
            ax.bar(x + i * width, vals, width, color=plt.cm.Greys(0.3 + 0.1 * i), label=name)
        ax.bar(x + len(schemes) * width, [o[k] for o in ours], width, color='tab:red',
               label='hemo_ros')
        ax.set_xticks(x + 0.4 - width / 2)
        ax.set_xticklabels([f'{c.split("_")[-1]}\n{s}' for c, s, _k in sites], fontsize=8)
        ax.set_ylabel(f'RMS error of {"pressure" if quantity == "P" else "flow"} [%]')
    axes[0].legend(fontsize=7, ncol=2)
    return save_figure(fig, out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the tables into this page (docs/validation.md)')
    ap.add_argument('--coupled', action='store_true',
                    help='also the bifurcation with an axisymmetric parent (minutes)')
    ap.add_argument('--plots', default=str(ROOT / 'docs'), help='folder of the PNG plots')
    args = ap.parse_args()
    if not REF.exists():
        raise SystemExit(f'reference data not found in {REF}')
    published = json.loads(TABLES.read_text())
    runs = [shipped('common_carotid', CCA, '1D (shipped case, CN 1 ms)'),
            shipped('common_carotid', CCA, '1D, dt = 5 ms', dt=5e-3),
            axisymmetric_carotid(),
            published_fv('common_carotid', CCA),
            shipped('aortic_bifurcation', IBIF, '1D (shipped case, CN 1 ms)'),
            shipped('aortic_bifurcation', IBIF, "1D, openBF deck's zero-pressure walls",
                    case=openbf_bifurcation()),
            published_fv('aortic_bifurcation', IBIF)]
    if args.coupled:
        runs.append(shipped('aortic_bifurcation', IBIF, 'axisymmetric parent, 1D daughters '
                            '(2 ms)', dt=2e-3, axisymmetric=('parent',)))
    header = ('case', 'model', 'site', 'quantity', *(f'{m} [%]' for m in METRICS), 'beats',
              'wall time')
    rows = comparison_rows(runs, published)
    print(markdown_table(header, rows))
    only = published_only_rows(published)
    only_header = ('benchmark', 'site', 'quantity', *(f'{m} [%], published' for m in METRICS))
    print(markdown_table(only_header, only))
    plots = Path(args.plots)
    wave_png = plot_waveforms(runs, plots / 'validation_waveforms.png')
    rms_png = plot_rms(runs, published, plots / 'validation_rms.png')
    print(f'plots: {wave_png}, {rms_png}')
    if args.markdown:
        command = 'bench/validation.py' + (' --coupled' if args.coupled else '')
        write_section(args.markdown, 'validation-3d', 'Boileau et al. (2015) benchmarks, the '
                      "paper's metrics", command, header, rows,
                      ['Each cell: ours (the six published schemes\' range, DCG LCG FEM FVM McC '
                       'STM; Tables IV and VIII of Boileau et al. 2015, Int. J. Numer. Meth. '
                       'Biomed. Eng. 31:e02732). Metrics eqs 10-13: RMS, MAX of the error, '
                       'SYS of the maximum, DIAS of the minimum; pressure relative to the 3D '
                       'reference point by point (SYS, DIAS: to its maximum, minimum), flow '
                       'to the reference peak; 3D(tau) against ours at tau + 56 ms (carotid) '
                       'or 1 ms (bifurcation), the paper\'s alignment. Runs periodic to '
                       '1e-4. The FV rows score the benchmark\'s own finite-volume solution '
                       'with this code: it reproduces the published FVM column (to 0.01), '
                       'which checks the metric.',
                       '',
                       '![pressure and flow against the 3D reference](validation_waveforms.png)',
                       '',
                       '![RMS errors beside the six published schemes](validation_rms.png)'])
        write_section(args.markdown, 'validation-withheld', 'Benchmarks with withheld '
                      'reference outputs: published values', command, only_header, only,
                      ['The upper thoracic aorta 3D reference, the 37-artery in vitro '
                       'measurements and the ADAN56 scheme outputs (no table in the paper) '
                       'are kept out of ../shared on purpose as independent acceptance '
                       'checks; this script cannot score them. Each cell: the six schemes\' '
                       'published range.'])


if __name__ == '__main__':
    main()
