"""Benchmark networks: the aortic bifurcation against the 3D reference (Boileau et al. 2015,
benchmark 4), and the 37-artery (Matthys 2007) and ADAN56 (Blanco 2015) networks reaching a
periodic state with physiological pressures and flows.

Figures (run with ``pytest -s`` to print them) are in the docstrings as measured.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Probe, load_case
from hemo_ros.solver.runner import run_periodic
from hemo_ros.solver.simulation import Simulation
from hemo_ros.units import MMHG
from hemo_ros.validation import rms_errors

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[1] / 'config' / 'cases'
# ADAN56 time step in its test: see test_adan56_periodic_and_physiological
ADAN56_DT = 5e-3
SITES = {'aorta_mid': ('B3D_AortaMid.txt', 'FV_aorta-bif.dat'),
         'junction': ('B3D_Junction.txt', 'FV_aorta_bif-bif.dat'),
         'iliac_mid': ('B3D_IliacMid.txt', 'FV_iliac-bif.dat')}
# Regression bounds of the bifurcation's (pressure, flow) RMS errors: about 10 % above the
# measured figures (test_aortic_bifurcation_against_3d_reference), so a solver change that
# alters the answer fails where the published-level 2 % / 5 % would not notice it.
REGRESSION = {'aorta_mid': (0.0110, 0.0060), 'junction': (0.0105, 0.0055),
              'iliac_mid': (0.0100, 0.0115)}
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


def test_aortic_bifurcation_against_3d_reference():
    """Boileau (2015) benchmark 4 at aorta midpoint, junction and iliac midpoint.

    Acceptance (issue 3): pressure RMS <= 2 % of the mean, flow RMS <= 5 % of the peak,
    Boileau's measures (relative RMS after the best time shift, hemo_ros.validation).
    Measured with the shipped case (9 quadratic elements per vessel, dt = 1 ms, periodic
    after 12 beats): p 0.99 / 0.94 / 0.91 %, q 0.54 / 0.49 / 1.03 %. The published FV
    scheme, computed the same way from its last cycle: p 0.40 / 0.46 / 0.57 %,
    q 0.81 / 1.08 / 0.54 %. The remaining pressure error is the 1D model's (it does not
    change from dt = 1 to 10 ms or from 4 to 9 elements per vessel; bench_networks.py).
    Shifts measured 1 / 1 / 0 ms. Regression bounds: REGRESSION, and shifts within 2 ms.
    """
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    period = case.inlets[0].period
    sim = Simulation(case)
    res = run_periodic(sim)
    assert res.converged, f'not periodic after {res.cycles} beats: {res.errors[-1]}'
    names = list(res.probe_names)
    for site, (b3d, fv) in SITES.items():
        t_ref, p_ref, q_ref = _si(np.loadtxt(reference_file(f'boileau2015_ibif/{b3d}')))
        k = names.index(site)
        ours = rms_errors(res.last.t, res.last.values[:, k, 0], res.last.values[:, k, 1],
                          t_ref, p_ref, q_ref, period)
        t_fv, p_fv, q_fv = _si(_last_cycle(
            np.loadtxt(reference_file(f'boileau2015_ibif/{fv}')), period))
        theirs = rms_errors(t_fv, p_fv, q_fv, t_ref, p_ref, q_ref, period)
        print(f'{site}: hemo_ros p {100 * ours.pressure:.2f} % q {100 * ours.flow:.2f} % '
              f'(shift {1e3 * ours.shift:.0f} ms); FV p {100 * theirs.pressure:.2f} % '
              f'q {100 * theirs.flow:.2f} %')
        assert ours.pressure <= 0.02, f'{site}: pressure RMS {ours.pressure:.2%} of mean'
        assert ours.flow <= 0.05, f'{site}: flow RMS {ours.flow:.2%} of peak'
        # the metric reproduces the FV scheme's published accuracy (about 0.5 % in pressure)
        assert theirs.pressure < 0.01 and theirs.flow < 0.02
        assert abs(ours.shift) <= 0.005       # no phase error beyond a few steps
        # regression of what we reach (see REGRESSION)
        p_max, q_max = REGRESSION[site]
        assert ours.pressure <= p_max and ours.flow <= q_max, (site, ours)
        assert abs(ours.shift) <= 0.002, (site, ours)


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
    """The in vitro 37-artery network of Matthys et al. (2007) J. Biomech. 40:3476.

    Periodicity tolerance 1e-3 (the case default: largest cycle-to-cycle change at equal
    phase, relative to the mean pressure and the peak flow), dt = 1 ms, reached after 12
    beats (11 with the case's probes only; the inlet and outlet probes count too). (At
    dt = 2 or 5 ms exactly it never becomes periodic: T = 0.821 s is 410.5 or 164.2 steps,
    the beats alternate between step phases and a 0.7-1.8 % flow change remains; with dt
    snapped to T / 410 or T / 164 it is periodic after 11 beats.) The rig was set
    up for adult resting pressures (Matthys 2007), so the ranges are normal adult resting
    ones (the paper's measured waveforms are not available numerically in
    ../shared/reference): aortic (v1) systolic 95-130 mmHg, diastolic 60-90 mmHg; the
    systolic peak rises along the aorta v1 -> v27 (pulse amplification) while the mean
    pressure falls slightly. Measured: v1 76 / 109 mmHg, mean 92.2; v27 74 / 113 mmHg, mean
    92.0; mean inflow 52.00 ml/s, sum of the 16 outlets' mean flows 52.04 ml/s.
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
        (108.5, 76.3, 92.2, 113.0, 92.0), rel=PIN_REL)


@pytest.mark.slow
def test_adan56_periodic_and_physiological():
    """ADAN56 (Blanco et al. 2015 IEEE TBME 62:736), Boileau (2015) benchmark 6, 77 segments.

    Run at dt = ADAN56_DT = 5 ms with the shipped 1 cm elements: the coarsest step that is
    still correct (bench_networks.py: against the dt = 1 ms run the last beat differs by RMS
    0.43 % of mean pressure and 1.8 % of peak flow at worst over the 12 sites, inside the
    2 % / 5 % budget used for the bifurcation; 10 ms gives 0.9 % / 3.8 %), and 5x cheaper
    than 1 ms (about 15-20 s instead of 60-200 s on a shared 2-core machine). Periodic
    after 11 beats with the case default tolerance 1e-3. Ranges: normal adult resting
    values (the FV reference outputs of Boileau's benchmark 6 are not in
    ../shared/reference): aortic arch systolic 100-150 mmHg, diastolic 60-95 mmHg; femoral
    systolic above the arch's (amplification); radial mean below the arch's; mean flows:
    common carotid 4-10 ml/s, internal carotid 3-7 ml/s, renal 6-15 ml/s. Measured at
    dt = 5 ms (1 ms within 0.5 mmHg): arch 84 / 123 mmHg (mean 106), femoral 134 mmHg
    systolic, radial mean 94 mmHg; carotid 7.8, internal carotid 4.9, renal 12.2 ml/s;
    mean inflow 112.91 ml/s, sum of the outlets' mean flows 112.96 ml/s.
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
        (123.3, 83.7, 105.9, 134.0, 93.6), rel=PIN_REL)
    assert [flows[n] for n in ('common_carotid_R', 'internal_carotid_R', 'renal_R')] == \
        pytest.approx([7.839, 4.856, 12.208], rel=PIN_REL)

