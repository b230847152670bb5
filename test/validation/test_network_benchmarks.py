"""Benchmark networks: the aortic bifurcation against the 3D reference (Boileau et al. 2015,
benchmark 4), and the 37-artery (Matthys 2007) and ADAN56 (Blanco 2015) networks reaching a
periodic state with physiological pressures and flows.

Figures (run with ``pytest -s`` to print them) are in the docstrings as measured.
"""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Probe, load_case
from hemo_ros.importers.openbf import import_openbf
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic
from hemo_ros.units import MMHG
from hemo_ros.validation import BOILEAU_LAGS, boileau_errors, rms_errors

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
# ADAN56 time step in its test: see test_adan56_periodic_and_physiological
ADAN56_DT = 5e-3
SITES = {'aorta_mid': ('B3D_AortaMid.txt', 'FV_aorta-bif.dat', 'aortaMid'),
         'junction': ('B3D_Junction.txt', 'FV_aorta_bif-bif.dat', 'aortaEnd_Junction'),
         'iliac_mid': ('B3D_IliacMid.txt', 'FV_iliac-bif.dat', 'iliacMid')}
# Regression bounds of the bifurcation's RMS errors, Boileau (2015) eqs 10 (pressure, pointwise
# relative) and 12 (flow, relative to the peak): about 10 % above the figures measured in
# test_aortic_bifurcation_against_3d_reference (pressure 0.38 / 0.42 / 0.45 %, flow 0.88 / 1.18
# / 0.71 %), so a solver change that alters the answer fails where the 0.5 % would not.
REGRESSION = {'aorta_mid': (0.0043, 0.0097), 'junction': (0.0047, 0.0130),
              'iliac_mid': (0.0050, 0.0080)}
# Pins of the whole-network figures: within 0.5 % of the measured values (docstrings below).
# The runs stop when a beat changes by < 1e-3 of the mean pressure (~0.1 mmHg), so an equally
# accurate run that stops a beat earlier or later stays 4-7x inside; a 2 % change of the
# wall stiffness or a 1 % outflow loss moves the pressures by more.
PIN_REL = 5e-3


def _si(d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t [s], p [Pa], q [m^3/s] from a Boileau file's t [s], P [kPa], Q [ml/s] columns."""
    return d[:, 0], 1e3 * d[:, 1], 1e-6 * d[:, 2]


def _last_cycle(d: np.ndarray, period: float) -> np.ndarray:
    """The last complete cycle of a whole-run FV file, times shifted to start at 0."""
    n = int(np.floor(d[-1, 0] / period + 1e-9))
    t0 = (n - 1) * period
    c = d[(d[:, 0] >= t0 - 1e-9) & (d[:, 0] < t0 + period - 1e-9)].copy()
    c[:, 0] -= t0
    return c


def _published() -> dict:
    """Boileau (2015) Tables IV, VI, VIII, X (six schemes' errors, %) as published."""
    path = reference_file('boileau2015_published_tables/boileau2015_tables_IV_VI_VIII_X.json')
    return json.loads(path.read_text())


def _site_errors(t, p, q, site, period):
    """Boileau eqs 10-13 of pressure and flow at a bifurcation site against the 3D file."""
    t_ref, p_ref, q_ref = _si(np.loadtxt(reference_file(f'boileau2015_ibif/{SITES[site][0]}')))
    lag = BOILEAU_LAGS['aortic_bifurcation']
    return (boileau_errors(t, p, t_ref, p_ref, period, lag, pressure=True),
            boileau_errors(t, q, t_ref, q_ref, period, lag, pressure=False))


def _pct(err) -> str:
    return ' '.join(f'{x:.2f}' for x in err.as_percent())


@pytest.fixture(scope='module')
def bifurcation_run():
    """The shipped bifurcation run to a periodic state (its own settings)."""
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    res = run_periodic(Simulation(case))
    assert res.converged, f'not periodic after {res.cycles} beats: {res.errors[-1]}'
    return case, res


def test_aortic_bifurcation_against_3d_reference(bifurcation_run):
    """Boileau (2015) benchmark 4 at aorta midpoint, junction and iliac midpoint.

    Acceptance (issue 12): pressure RMS <= 0.5 % at every site in the paper's own metric
    (Table VIII: eq 10, relative to the reference point by point, 3D(tau) compared with
    ours at tau + 1 ms, hemo_ros.validation.boileau_errors), the level of the six published
    schemes (0.37-0.47 %). Measured with the shipped case (9 quadratic elements per vessel,
    dt = 1 ms, periodic to 1e-4): pressure 0.39 / 0.43 / 0.46 %, flow 0.88 / 1.18 / 0.72 %
    (published 0.71-0.89 / 0.46-1.20 / 0.65-0.92 %). Before the fix (the openBF deck's
    zero-pressure walls, test_openbf_zero_pressure_walls_overestimate_the_pulse) pressure
    1.00 / 0.97 / 0.97 %. The same function applied to the published FV solution
    reproduces Table VIII's FVM column to 0.01 (the metric is the paper's). (Without the
    extrapolation the run stopped at 1e-3 after 12 beats, 0.08 % above these figures.)
    """
    case, res = bifurcation_run
    period = case.inlets[0].period
    published = _published()
    table = published['TableVIII_aorticBifurcation_vs_3D']
    fvm = published['schemes_order'].index('FVM')
    names = list(res.probe_names)
    for site, (b3d, fv, paper_site) in SITES.items():
        k = names.index(site)
        ours_p, ours_q = _site_errors(res.last.t, res.last.values[:, k, 0],
                                      res.last.values[:, k, 1], site, period)
        t_fv, p_fv, q_fv = _si(_last_cycle(
            np.loadtxt(reference_file(f'boileau2015_ibif/{fv}')), period))
        fv_p, fv_q = _site_errors(t_fv, p_fv, q_fv, site, period)
        print(f'{site} (RMS MAX SYS DIAS, %): hemo_ros P {_pct(ours_p)} Q {_pct(ours_q)}; '
              f'FV P {_pct(fv_p)} Q {_pct(fv_q)}')
        assert ours_p.rms <= 0.005, f'{site}: pressure RMS {ours_p.rms:.2%}'      # issue 12
        # the metric is the paper's: the FV solution scores its published Table VIII values
        for name, err in (('P', fv_p), ('Q', fv_q)):
            fvm_column = [table[paper_site][f'{m}_{name}'][fvm]
                          for m in ('RMS', 'MAX', 'SYS', 'DIAS')]
            np.testing.assert_allclose(err.as_percent(), fvm_column, atol=0.011)
        p_max, q_max = REGRESSION[site]
        assert ours_p.rms <= p_max and ours_q.rms <= q_max, (site, ours_p, ours_q)
        # no phase error beyond a step: the best shift of the older measure
        best = rms_errors(res.last.t, res.last.values[:, k, 0], res.last.values[:, k, 1],
                          *_si(np.loadtxt(reference_file(f'boileau2015_ibif/{b3d}'))), period)
        assert abs(best.shift) <= 0.002, (site, best)


def test_openbf_zero_pressure_walls_overestimate_the_pulse(bifurcation_run):
    """The diagnosis of issue 12: openBF_ibif.yaml's walls are not the benchmark's.

    openBF rescales the benchmark's diastolic radii and thicknesses (8.6 / 6.0 mm, 1.032 /
    0.72 mm at 9466.67 Pa, Boileau 2015 Table VII) to a zero-pressure reference (7.581 /
    5.492 mm, 0.9 / 0.68 mm), which makes dp/dr = (4/3) E h / r^2 12-13 % stiffer: the
    imported deck's pulse at the aortic midpoint is 17.23 / 9.13 kPa (3D 17.00 / 9.31, FV
    16.90 / 9.36) and its pressure RMS 1.03 % (measured, dt = 1 ms, tolerance 1e-3 with
    the extrapolation); the shipped case's 16.90 / 9.36 kPa. Bounds: the deck's pulse
    pressure at least 0.35 kPa above the shipped case's (measured 0.56) and its RMS above
    0.8 %.
    """
    case, res = bifurcation_run
    deck = import_openbf(reference_file('boileau2015_ibif/openBF_ibif.yaml'))
    deck = dataclasses.replace(deck, probes=case.probes, solver=case.solver)
    res_deck = run_periodic(Simulation(deck))
    k = list(res.probe_names).index('aorta_mid')
    pulse = {}
    for label, r in (('shipped', res), ('deck', res_deck)):
        p = r.last.values[:, k, 0]
        pulse[label] = p.max() - p.min()
        rms = _site_errors(r.last.t, p, r.last.values[:, k, 1], 'aorta_mid',
                           case.inlets[0].period)[0].rms
        print(f'{label}: aorta_mid {p.max() / 1e3:.2f} / {p.min() / 1e3:.2f} kPa, '
              f'pressure RMS {100 * rms:.2f} %')
    assert pulse['deck'] - pulse['shipped'] > 350.0
    assert rms > 0.008


def test_time_alignments_are_the_published_ones():
    """BOILEAU_LAGS are the alignments stated with the published tables (section 3)."""
    stated = _published()['time_alignment_3D']
    for case, key in (('common_carotid', 'commonCarotid'),
                      ('upper_thoracic_aorta', 'upperThoracicAorta'),
                      ('aortic_bifurcation', 'aorticBifurcation')):
        assert f'kT+{BOILEAU_LAGS[case]:g}+tau' in stated[key], (case, stated[key])


# ---- whole networks ---------------------------------------------------------------------------

def _run_network(name: str, dt: float):
    """Run a shipped network to its periodic state with probes at the inlet and every outlet.

    Returns the run result, the probe names and the case.
    """
    case = load_case(CASES / f'{name}.yaml')
    extra = [Probe('inlet', case.inlets[0].vessel, 0.0)]
    extra += [Probe(f'out:{o.vessel}', o.vessel, 1.0) for o in case.outlets]
    case = dataclasses.replace(case, probes=tuple(case.probes) + tuple(extra),
                               solver=dataclasses.replace(case.solver, dt=dt))
    sim = Simulation(case)
    res = run_periodic(sim)                  # raises SolverDivergence on any failed step
    return res, list(res.probe_names), case


def _stats(res, names, probe):
    """(systolic, diastolic, mean) pressure [mmHg] and mean flow [ml/s] at a probe."""
    k = names.index(probe)
    t, p, q = res.last.t, res.last.values[:, k, 0] / MMHG, res.last.values[:, k, 1] * 1e6
    assert np.allclose(np.diff(t), t[1] - t[0])    # uniform samples over [0, T): plain mean
    return p.max(), p.min(), p.mean(), q.mean()


def _check_outflow_balance(res, names, case):
    """Mean outflow of all outlets over the periodic beat equals the mean inflow.

    Tolerance 0.5 %: the end rows carry the characteristic compatibility instead of the
    bare mass balance (conservation to discretisation error, 1e-3 on a single vessel in
    test_physics_1d), and the periodicity tolerance 1e-3 leaves a small change of stored
    volume over the beat.
    """
    q_in = _stats(res, names, 'inlet')[3]
    q_out = sum(_stats(res, names, f'out:{o.vessel}')[3] for o in case.outlets)
    print(f'mean inflow {q_in:.3f} ml/s, sum of mean outflows {q_out:.3f} ml/s')
    assert q_out == pytest.approx(q_in, rel=5e-3)


@pytest.mark.slow
def test_matthys37_periodic_and_physiological():
    """The in vitro 37-artery network of Matthys et al. (2007) J. Biomech. 40:3476, as
    Boileau (2015) benchmark 5 prescribes it (hemo_ros.importers.benchmark5; its inputs and
    physics: test_benchmark5.py).

    Periodicity tolerance 1e-3 (the case default: largest cycle-to-cycle change at equal
    phase, relative to the mean pressure and the peak flow), dt = 1 ms (T = 0.827 s is 827
    steps), reached after 6 beats with the extrapolation of periodic_start (the inlet and
    outlet probes count too). The rig was set up for adult resting pressures (Matthys
    2007), so the ranges are normal adult resting ones (the measured waveforms are withheld
    from ../shared/reference): aortic (v1) systolic 95-130 mmHg, diastolic 60-90 mmHg; the
    systolic peak rises along the aorta v1 -> v27 (pulse amplification) while the mean
    pressure falls slightly. Measured: v1 79.1 / 111.8 mmHg, mean 95.2; v27 max 116.4 mmHg,
    mean 95.1; mean inflow 52.00 ml/s, sum of the 16 outlets' mean flows 51.98 ml/s. (The
    openBF-based case before issue 12: T = 0.821 s, no outflow pressure, v1 mean 92.0.)
    """
    res, names, case = _run_network('matthys37', 1e-3)
    assert res.converged, f'not periodic after {res.cycles} beats: {res.errors[-1]}'
    sys1, dia1, mean1, _ = _stats(res, names, 'v1_mid')
    sys27, _, mean27, _ = _stats(res, names, 'v27_mid')
    print(f'matthys37: {res.cycles} beats; v1 {dia1:.1f}/{sys1:.1f} mmHg (mean {mean1:.1f}); '
          f'v27 max {sys27:.1f} mean {mean27:.1f}')
    assert 95.0 <= sys1 <= 130.0 and 60.0 <= dia1 <= 90.0
    assert sys27 > sys1 and mean27 < mean1
    _check_outflow_balance(res, names, case)
    # regression of today's figures (PIN_REL)
    assert (sys1, dia1, mean1, sys27, mean27) == pytest.approx(
        (111.8, 79.1, 95.2, 116.4, 95.1), rel=PIN_REL)


@pytest.mark.slow
def test_adan56_periodic_and_physiological():
    """ADAN56 (Blanco et al. 2015 IEEE TBME 62:736), Boileau (2015) benchmark 6, 77 segments.

    Run at dt = ADAN56_DT = 5 ms with the shipped 1 cm elements: the coarsest step that is
    still correct (against the dt = 1 ms run the last beat differs by RMS 0.44 % in pressure
    and 1.46 % of peak flow at worst over the 12 sites, Boileau 2015 eqs 10-11, measured with
    the benchmark's definitions of issue 24; bench_networks.py gave 0.43 % / 1.8 % before),
    and 5x cheaper than 1 ms (about 15-20 s instead of 60-200 s on a shared 2-core machine).
    Periodic after 8-9 beats with the case default tolerance 1e-3 and the extrapolation of
    periodic_start. Ranges: normal adult resting
    values (the FV reference outputs of Boileau's benchmark 6 are not in
    ../shared/reference): aortic arch systolic 100-150 mmHg, diastolic 60-95 mmHg; femoral
    systolic above the arch's (amplification); radial mean below the arch's; mean flows:
    common carotid 4-10 ml/s, internal carotid 3-7 ml/s, renal 6-15 ml/s. Measured at
    dt = 5 ms: arch 82.2 / 120.7 mmHg (mean 104.3), femoral 137.9 mmHg systolic, radial
    mean 92.8 mmHg; carotid 7.74, internal carotid 4.79, renal 12.16 ml/s; mean inflow
    112.41 ml/s, sum of the outlets' mean flows 112.41 ml/s. (Issue 24 set the benchmark's
    total-pressure junctions, alpha = 1 and eq 17 thickness at the local radius: before,
    arch 83.2 / 122.9 mmHg, femoral systolic 133.6 mmHg, the smaller aortic and larger leg
    pulses of the published solution. Issue 12 set the benchmark's density 1040 kg/m^3 and
    its inflow: before, arch mean 105.9 mmHg, inflow 112.91 ml/s.)
    """
    res, names, case = _run_network('adan56', ADAN56_DT)
    assert res.converged, f'not periodic after {res.cycles} beats: {res.errors[-1]}'
    sys_a, dia_a, mean_a, _ = _stats(res, names, 'aortic_arch_I_mid')
    sys_f = _stats(res, names, 'femoral_R_I_mid')[0]
    mean_r = _stats(res, names, 'radial_R_mid')[2]
    flows = {n: _stats(res, names, f'{n}_mid')[3]
             for n in ('common_carotid_R', 'internal_carotid_R', 'renal_R')}
    print(f'adan56: {res.cycles} beats; arch {dia_a:.1f}/{sys_a:.1f} (mean {mean_a:.1f}) mmHg, '
          f'femoral systolic {sys_f:.1f}, radial mean {mean_r:.1f}; flows {flows}')
    assert 100.0 <= sys_a <= 150.0 and 60.0 <= dia_a <= 95.0
    assert sys_f > sys_a and mean_r < mean_a
    assert 4.0 <= flows['common_carotid_R'] <= 10.0
    assert 3.0 <= flows['internal_carotid_R'] <= 7.0
    assert 6.0 <= flows['renal_R'] <= 15.0
    _check_outflow_balance(res, names, case)
    # regression of today's figures (PIN_REL)
    assert (sys_a, dia_a, mean_a, sys_f, mean_r) == pytest.approx(
        (120.7, 82.2, 104.3, 137.9, 92.8), rel=PIN_REL)
    assert [flows[n] for n in ('common_carotid_R', 'internal_carotid_R', 'renal_R')] == \
        pytest.approx([7.741, 4.793, 12.160], rel=PIN_REL)

