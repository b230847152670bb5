"""Comparison studies (hemo_ros.studies) on a coarse common carotid: outputs and physics.

Coarse resolution: dt = 2 ms, 6 quadratic elements, 5 beats per variant (the shipped case
is periodic to 2e-4 after 5 beats at 1 ms). Every check is against an independent
computation (numpy on the written CSV, a direct solver run, Poiseuille's law, the
Windkessel's mean balance), not against stored numbers.
"""
from __future__ import annotations

from dataclasses import replace
import math
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Wall, load_case
from hemo_ros.laws.blood import MU_INF_CHO_KENSEY, blood_from_case
from hemo_ros.laws.wall_presets import (
    OMEGA,
    PERIOD,
    R_REF,
    TAN_LOSS,
    dynamic_stiffness,
    elastic_stiffness,
    viscoelastic_variant,
    wall,
)
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic
from hemo_ros.studies import STUDIES, run_study, study_result, with_resolution
from hemo_ros.studies.common import ML, MMHG, StudyPlan, Variant, read_waveforms_csv, run_plan

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
DT, ELEMENTS, CYCLES = 2.0e-3, 6, 5


@pytest.fixture(scope='module')
def carotid():
    """The Boileau common carotid at the coarse test resolution."""
    return with_resolution(load_case(CASES / 'common_carotid.yaml'), DT, ELEMENTS)


@pytest.fixture(scope='module')
def studies(carotid, tmp_path_factory):
    """Report, result and CSV columns of every study on the coarse carotid."""
    out = {}
    for name in STUDIES:
        prefix = tmp_path_factory.mktemp(name) / f'cca_{name}'
        report, result = study_result(name, carotid, out_prefix=str(prefix), cycles=CYCLES)
        out[name] = (report, result, prefix, read_waveforms_csv(Path(f'{prefix}.csv')))
    return out


def report_rows(report: str, probe: str) -> list[list[str]]:
    """Whitespace-split table rows of ``probe``'s section of a report."""
    section = report.split(f'\nprobe {probe} ')[1].split('\nprobe ')[0]
    return [line.split() for line in section.splitlines()[1:] if line.startswith('  ')]


def tables(report: str, probe: str) -> list[dict[str, list[float]]]:
    """The numeric tables of a probe's section: [stats, diffs window 1, ...] by variant."""
    out: list[dict[str, list[float]]] = []
    for row in report_rows(report, probe):
        if row[0] in ('variant', 'differences', 'mmHg'):
            if row[0] == 'variant':
                out.append({})
            continue
        out[-1][row[0].rstrip('*')] = [float(x) for x in row[1:]]
    return out


@pytest.mark.parametrize('name', sorted(STUDIES))
def test_outputs_written(studies, carotid, name):
    report, result, prefix, cols = studies[name]
    png = Path(f'{prefix}.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20_000
    nt = round(PERIOD / DT)
    assert cols['t'].shape == (nt,)
    expected = {f'{v.name}/{p.name}/{k}' for v in result.plan.variants
                for p in carotid.probes for k in 'pqA'}
    assert set(cols) == expected | {'t'}
    assert all(np.all(np.isfinite(c)) for c in cols.values())
    for v in result.plan.variants:
        run = result.runs[v.name]
        assert run.cycles == CYCLES and not run.error
        assert run.periodicity[0] < 1e-2     # close to periodic after 5 coarse beats
    assert f'wrote {prefix}.csv' in report


@pytest.mark.parametrize('name', sorted(STUDIES))
def test_report_numbers_match_csv(studies, name):
    """Every table entry equals numpy on the CSV, to the report's rounding."""
    report, result, _, cols = studies[name]
    base = result.plan.baseline
    t = cols['t']
    for probe in ('inlet', 'mid', 'outlet'):
        stats, *diff_tables = tables(report, probe)
        for v in result.plan.variants:
            p, q = cols[f'{v.name}/{probe}/p'] / MMHG, cols[f'{v.name}/{probe}/q'] / ML
            want = [p.max(), p.min(), p.mean(), p.max() - p.min(), q.max(), q.min(), q.mean()]
            # 2 decimals (pressure), 3 (flow) in the table: half a unit of the last digit
            assert np.allclose(stats[v.name][:7], want, rtol=0, atol=6e-3)
            pb, qb = cols[f'{base}/{probe}/p'] / MMHG, cols[f'{base}/{probe}/q'] / ML
            for window, table in zip(result.plan.windows, diff_tables):
                if v.name == base:
                    assert v.name not in table
                    continue
                m = (t / PERIOD >= window.start - 1e-9) & (t / PERIOD < window.end - 1e-9)
                want = [p[m].max() - pb[m].max(), p[m].mean() - pb[m].mean(),
                        np.ptp(p[m]) - np.ptp(pb[m]), np.sqrt(np.mean((p[m] - pb[m]) ** 2)),
                        q[m].max() - qb[m].max(), q[m].mean() - qb[m].mean(),
                        np.sqrt(np.mean((q[m] - qb[m]) ** 2))]
                assert np.allclose(table[v.name][:7], want, rtol=0, atol=6e-4)


def test_parabolic_variant_equals_direct_run(studies, carotid):
    """The gamma-2 variant is the case itself (polynomial gamma 2): a direct run agrees.

    CSV values carry 10 significant digits, so rtol 1e-9.
    """
    _, result, _, cols = studies['profiles']
    assert result.plan.baseline == 'parabolic'
    res = run_periodic(Simulation(carotid), cycles=CYCLES, tol=0.0, min_cycles=CYCLES)
    for k, name in enumerate(res.probe_names):
        for j, key in enumerate('pqA'):
            np.testing.assert_allclose(cols[f'parabolic/{name}/{key}'], res.last.values[:, k, j],
                                       rtol=1e-9, atol=0)


def test_variant_equal_to_baseline_has_zero_differences(carotid, tmp_path):
    plan = StudyPlan('check', 'Identical variants', (Variant('a', carotid), Variant('b', carotid)),
                     'a')
    report, result = run_plan(plan, str(tmp_path / 'same'), cycles=3)
    for probe in carotid.probes:
        d = result.diffs[probe.name]['b']['whole beat']
        assert all(value == 0.0 for value in d.values()), d
    assert report.count('wrote ') == 2


def mean_drop(cols, variant):
    """Beat-mean pressure drop inlet -> outlet [Pa]."""
    return np.mean(cols[f'{variant}/inlet/p'] - cols[f'{variant}/outlet/p'])


def test_profiles_mean_pressure_drop_is_poiseuille_like(studies, carotid):
    """Beat-mean drop ~ rho K_R L q_mean / A_mean^2 with each profile's K_R (SCIENCE.md 1).

    Averaging the momentum equation over a periodic beat removes dq/dt; what remains is the
    friction plus a convective term (q^2/A changes along z by the ~1 % area change: < 1 % of
    the drop). Evaluating q/A^2 at the means ignores the correlation of q and A over the beat
    (A varies by +-7 %): a few per cent. Tolerance 10 %.
    """
    _, _, _, cols = studies['profiles']
    v = carotid.vessels[0]
    rho, mu = carotid.blood.density, carotid.blood.viscosity
    nu = mu / rho
    for name in ('flat', 'parabolic', 'gamma9'):
        A = np.mean(cols[f'{name}/mid/A'])
        q = np.mean(cols[f'{name}/mid/q'])
        if name == 'flat':
            d = math.sqrt(nu * PERIOD / (2.0 * math.pi))         # Stokes layer
            K_R = 2.0 * math.pi * nu * math.sqrt(A / math.pi) / d
        else:
            K_R = 2.0 * math.pi * nu * (4.0 if name == 'parabolic' else 11.0)
        predicted = rho * K_R * v.length * q / A ** 2
        assert mean_drop(cols, name) == pytest.approx(predicted, rel=0.10), name
    # gamma 9 has 22/8 the friction of the parabolic profile (the same flow and area)
    ratio = mean_drop(cols, 'gamma9') / mean_drop(cols, 'parabolic')
    assert ratio == pytest.approx(22.0 / 8.0, rel=0.05)


@pytest.mark.parametrize('name', sorted(STUDIES))
def test_mean_outlet_pressure_is_windkessel_balance(studies, carotid, name):
    """Beat-mean outlet pressure = R1 q_out + R2 q_out for every variant.

    Over one beat C (p_c(T) - p_c(0)) / T = q_out - mean(p_c) / R2 exactly, so the balance
    holds up to R2 C / T (0.3 here) times the beat-to-beat pressure change, which the run
    reports (periodicity, relative to the mean pressure): that is the tolerance.
    """
    if name == 'rheology-axisym':
        pytest.skip('axisymmetric outlet probe is the nodal pressure; the Windkessel holds the '
                    'weakly imposed traction, which differs by the discretisation error '
                    '(test_coupled.py)')
    _, result, _, cols = studies[name]
    out = carotid.outlets[0]
    for v in result.plan.variants:
        q = np.mean(cols[f'{v.name}/outlet/q'])
        p = np.mean(cols[f'{v.name}/outlet/p'])
        tol = result.runs[v.name].periodicity[0] * p
        assert abs(p - (out.R1 + out.R2) * q) <= tol, v.name


def test_wall_presets_dynamic_stiffness():
    """Harmonic probe of the tube laws against their analytic complex moduli."""
    el = wall('linear_elastic')
    k = elastic_stiffness(el, R_REF)
    storage, loss = dynamic_stiffness(el, R_REF, OMEGA)
    assert storage == pytest.approx(k, rel=1e-12) and abs(loss) < 1e-9 * k
    # SLS (Fung 1993): E'/E_R = (1 + w^2 ts te) / (1 + w^2 te^2), tan d = w (ts - te) / (...)
    sls = wall('sls')
    ts, te, w = sls.tau_sigma, sls.tau_epsilon, OMEGA
    storage, loss = dynamic_stiffness(sls, R_REF, OMEGA)
    assert storage / k == pytest.approx((1 + w * w * ts * te) / (1 + w * w * te * te), rel=1e-4)
    assert loss / storage == pytest.approx(TAN_LOSS, rel=1e-3)   # peak loss tangent at omega
    # matched variants: storage equals the elastic stiffness, KV exactly E (analytically)
    for kind in ('kelvin_voigt', 'sls', 'two_layer'):
        v = viscoelastic_variant(kind, el, R_REF, PERIOD)
        storage, loss = dynamic_stiffness(v, R_REF, OMEGA)
        # KV: backward-difference strain rate, O(omega dt) = 0.3 % at 1000 steps per cycle
        assert storage == pytest.approx(k, rel=3e-3 if kind == 'kelvin_voigt' else 1e-9)
        assert 0.15 < loss / storage < 0.3          # about tan 15 deg = 0.27
    for kind in ('kelvin_voigt', 'sls'):              # the recipe is the tests' carotid wall
        assert viscoelastic_variant(kind, el, R_REF, PERIOD, match_storage=False) == wall(kind)


def test_viscoelastic_walls_dissipate_and_damp(studies):
    """A viscoelastic wall dissipates (loop integral of p dA > 0; zero when elastic, whose p(A)
    is single-valued) and leaves the mean pressure alone (set by the Windkessel balance).

    Pulse pressure and peak: not theorems but the measured signs for this case (carotid,
    prescribed inflow, storage stiffness matched at the heart rate): the viscous walls lower the
    pulse pressure at every probe (full resolution: by 0.3-0.8 mmHg) and Kelvin-Voigt, whose
    storage modulus is E at every frequency, lowers the systolic peak (0.3-0.5 mmHg). Asserted
    with a margin of 0.1 mmHg, 20x the report's rounding and above the coarse-vs-fine change.
    In the aortic bifurcation the same walls raise peak and pulse pressure (docs/studies.md), so
    these two checks are tied to the carotid.
    """
    _, result, _, _ = studies['walls']
    for probe in ('inlet', 'mid', 'outlet'):
        stats, diffs = result.stats[probe], result.diffs[probe]
        visco = ('kelvin_voigt', 'sls', 'two_layer')
        smallest = min(stats[v]['work'] for v in visco)
        assert smallest > 0.5                                   # mJ/m per beat
        assert abs(stats['elastic']['work']) < 1e-3 * smallest
        for v in visco:
            d = diffs[v]['whole beat']
            assert d['dpp'] < -0.1, (probe, v, d['dpp'])
            assert abs(d['dp_mean']) < 0.05, (probe, v)        # < 5e-4 of the mean pressure
        assert diffs['kelvin_voigt']['whole beat']['dp_max'] < -0.1


def test_rheology_friction_effects(studies, carotid):
    """Newtonian mu 3.45 vs 4 mPa s scales the beat-mean drop by 0.8625 (friction-dominated,
    convective part < 1 %); the shear-thinning laws change the diastolic drop as the
    quasi-steady friction estimate 8 pi L q (mu(gd_w) - mu) / A^2, gd_w = 4 |q| / (A R),
    predicts (the 1D model's approximation, evaluated at the midpoint; inertia and convection
    cancel between variants with the same flow).

    Measured: the drop ratio is 0.74 % below the viscosity ratio (the convective part);
    the five laws' drop changes (-5.7 to +4.0 Pa) are 0.06-0.29 % below the estimate
    (carreau 0.08, carreau_yasuda 0.29, power_law 0.11, casson 0.06, cross 0.14 %).
    Bounds just above those: 1 % and 0.4 % (relative, no absolute slack).
    """
    _, result, _, cols = studies['rheology']
    ratio = mean_drop(cols, 'newtonian_mu_inf') / mean_drop(cols, 'newtonian')
    assert ratio == pytest.approx(MU_INF_CHO_KENSEY / carotid.blood.viscosity, rel=0.01)
    t, L, mu = cols['t'], carotid.vessels[0].length, carotid.blood.viscosity
    dia = t / PERIOD >= 0.6
    drop_n = (cols['newtonian/inlet/p'] - cols['newtonian/outlet/p'])[dia]
    for v in result.plan.variants[2:]:
        q, A = cols[f'{v.name}/mid/q'][dia], cols[f'{v.name}/mid/A'][dia]
        rate = 4.0 * np.abs(q) / (A * np.sqrt(A / np.pi))
        mu_w = blood_from_case(v.case.blood).viscosity(rate)
        estimate = np.mean(8.0 * np.pi * L * q * (mu_w - mu) / A ** 2)
        drop = (cols[f'{v.name}/inlet/p'] - cols[f'{v.name}/outlet/p'])[dia]
        assert np.mean(drop - drop_n) == pytest.approx(estimate, rel=4e-3), v.name


def test_bad_input_names_the_field(carotid):
    with pytest.raises(ValueError, match='probe-name'):
        run_study('profiles', carotid, probe='nowhere')
    with pytest.raises(ValueError, match='unknown study'):
        run_study('stents', carotid)
    olufsen = Wall(kind='olufsen', k1=2e6, k2=-2253.0, k3=8.65e4)
    bad = replace(carotid, vessels=(replace(carotid.vessels[0], wall=olufsen),))
    with pytest.raises(ValueError, match='linear_elastic'):
        run_study('walls', bad)
