"""openBF and svOneDSolver importers against the published input files in shared/reference.

Reference inputs are read in place (never copied); the tests skip with a message when the
folder is absent. Expected values come from the input files themselves (counted
independently of the importer), from shared/reference/README.md, from an independent
transcription (devi-raksha/blood-flow) or from the analytic solutions stated in the
svOneDSolver decks.
"""
import csv
import dataclasses
import math
from pathlib import Path
import re
import shutil

import numpy as np
import pytest
import yaml

from hemo_ros.case import load_case
from hemo_ros.importers import import_openbf, import_svoned, resample_periodic
from hemo_ros.importers.openbf import avolio_thickness, characteristic_impedance
from hemo_ros.importers.shipped import main as build_shipped
from hemo_ros.units import MMHG

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT.parent / 'shared' / 'reference'
SV1D = REF / 'xiao2014_svOneDSolver'
OPENBF = sorted(REF.glob('*/openBF_*.yaml'))

needs_ref = pytest.mark.skipif(not REF.is_dir(), reason=f'reference data not found at {REF} '
                               '(shared/reference next to the repository)')


def _count(path, key):
    """Occurrences of a `key:` line in an openBF file, counted from the raw text."""
    return len(re.findall(rf'^\s*-?\s*{re.escape(key)}:', path.read_text(), re.MULTILINE))


def _sorted_inlet(yaml_path, tmp_path):
    """Inlet rows sorted by time: the circle of Willis file has a pair out of order."""
    tq = np.loadtxt(next(yaml_path.parent.glob('openBF_*_inlet.dat')))
    out = tmp_path / 'inlet.dat'
    np.savetxt(out, tq[np.argsort(tq[:, 0], kind='stable')])
    return out


# ---- openBF ------------------------------------------------------------------------------

@needs_ref
@pytest.mark.parametrize('path', OPENBF, ids=[p.stem for p in OPENBF])
def test_openbf_import_counts_and_si(path, tmp_path):
    case = import_openbf(path)
    assert len(case.vessels) == _count(path, 'label')
    # the deck's solver section: cycles and convergence_tolerance (mmHg, absolute)
    deck = yaml.safe_load(path.read_text())['solver']
    assert case.solver.cycles == deck['cycles']
    assert case.solver.periodic_pressure_tol == pytest.approx(
        deck['convergence_tolerance'] * MMHG)
    # terminal vessels are the ones carrying R1 in the file
    assert len(case.outlets) == _count(path, 'R1')
    assert len(case.inlets) == 1
    for v in case.vessels:
        # SI magnitudes: radii in mm range, walls in kPa-MPa range, walls in sub-mm range
        assert 1e-4 < v.radius_proximal < 0.05 and 1e-4 < v.radius_distal < 0.05
        assert 1e4 < v.wall.E < 1e8 and 1e-5 < v.wall.thickness < 5e-3
        assert v.elements == max(1, math.ceil(v.length / 0.01 - 1e-9))
    peak = max(abs(q) for q in case.inlets[0].values)
    assert 1e-6 < peak < 1e-3                     # m^3/s: 1 ml/s .. 1 l/s


@needs_ref
def test_openbf_circle_of_willis_inlet_rows_are_sorted_and_said(tmp_path):
    """The digitised inlet has rows out of time order (row 14 at 0.0283 s, row 15 at
    0.0269 s, and others): the importer sorts them, as a sorted copy of the file gives, and
    says so in the case description."""
    path = REF / 'alastruey2007_circle_of_willis' / 'openBF_circle_of_willis.yaml'
    case = import_openbf(path)
    assert re.search(r'The inlet file had [1-9]\d* rows out of time order', case.description)
    by_hand = import_openbf(path, _sorted_inlet(path, tmp_path))
    assert case.inlets[0].t == by_hand.inlets[0].t
    assert case.inlets[0].values == by_hand.inlets[0].values


@needs_ref
def test_openbf_cca_values():
    case = import_openbf(REF / 'boileau2015_cca' / 'openBF_cca.yaml')
    (v,) = case.vessels
    # README: L = 0.126 m, E = 700 kPa, R0 = 2.6485 mm, h0 = 0.24 mm, gamma_profile = 2
    assert (v.length, v.wall.E, v.radius_proximal, v.wall.thickness) == (
        0.126, 7.0e5, 2.6485e-3, 0.24e-3)
    assert v.profile.gamma == 2.0 and v.wall.reference_pressure == 0.0
    o = case.outlets[0]
    assert (o.kind, o.R1, o.R2, o.C) == ('windkessel3', 2.4875e8, 1.8697e9, 1.7529e-10)
    assert (case.blood.density, case.blood.viscosity) == (1060.0, 4.0e-3)
    t, q = np.array(case.inlets[0].t), np.array(case.inlets[0].values)
    assert case.inlets[0].period == pytest.approx(1.1)
    # README: mean midpoint flow of the 3D reference 6.50 ml/s (3 digits)
    assert np.trapezoid(q, t) / t[-1] == pytest.approx(6.50e-6, rel=5e-3)


@needs_ref
def test_openbf_ibif_matches_shipped_bifurcation():
    """The deck is the shipped bifurcation except for its walls' reference state.

    openBF's R0 / h0 are a zero-pressure rescaling of the benchmark's diastolic r / h (the
    shipped case, Boileau 2015 Table VII: 8.6 / 6.0 mm, 1.032 / 0.72 mm at 9466.67 Pa).
    Under openBF's own law the deck inflates at that pressure to 8.49 / 5.94 mm (within
    1.5 % of the benchmark's radii) but is 12-13 % stiffer in dp/dr = (4/3) E h / r^2, the
    excess pulse pressure of issue 12 (test_network_benchmarks).
    """
    imported = import_openbf(REF / 'boileau2015_ibif' / 'openBF_ibif.yaml')
    shipped = load_case(ROOT / 'config' / 'cases' / 'aortic_bifurcation.yaml')
    for a, b in zip(imported.vessels, shipped.vessels):
        assert (a.name, a.length, a.elements, a.wall.E, a.profile.gamma) == (
            b.name, b.length, b.elements, b.wall.E, b.profile.gamma)
        # openBF's momentum flux is Q^2/A with the friction of its gamma_profile
        assert (a.profile.alpha, b.profile.alpha) == (1.0, None)
        assert a.wall.reference_pressure == 0.0
        pd = b.wall.reference_pressure
        k0 = 4.0 / 3.0 * a.wall.E * a.wall.thickness / a.radius_proximal
        r_at_pd = a.radius_proximal * (1.0 + pd / k0)
        assert r_at_pd == pytest.approx(b.radius_proximal, rel=0.015)
        stiffer = (a.wall.thickness / a.radius_proximal ** 2) / (
            b.wall.thickness / b.radius_proximal ** 2)
        assert 1.11 < stiffer < 1.14, (a.name, stiffer)
    assert [dataclasses.replace(o, venous_pressure=0.0) for o in imported.outlets] == \
        list(shipped.outlets)


@needs_ref
def test_openbf_adan56_thickness_matches_independent_transcription():
    """Our default h0 against an independent transcription's h.

    openBF's Avolio fit at the mean radius, against the per-segment h of the devi-raksha
    ADAN56 transcription (7 significant digits).
    """
    case = import_openbf(REF / 'boileau2015_adan56' / 'openBF_adan56.yaml')
    rows = list(csv.DictReader((REF / 'boileau2015_adan56' /
                                'DERIVED_devi-raksha_56_adnr_cells.csv').open()))
    # Same vessel order (that transcription swaps the lengths of femoral_R_I and
    # profunda_femoris_R, but not their radii, so only the thicknesses are compared).
    assert len(rows) == len(case.vessels) == 77
    np.testing.assert_allclose([float(r['h_wall']) for r in rows],
                               [v.wall.thickness for v in case.vessels], rtol=2e-6)
    assert {v.wall.reference_pressure for v in case.vessels} == {1.0e4}    # Pext = 10 kPa
    assert {v.profile.gamma for v in case.vessels} == {2.0}


def test_avolio_thickness_formula():
    # h0 = R (0.2802 exp(-505.3 R) + 0.1324 exp(-11.14 R)); at R = 10 mm by hand:
    expected = 0.01 * (0.2802 * math.exp(-5.053) + 0.1324 * math.exp(-0.1114))
    assert avolio_thickness(0.01) == pytest.approx(expected, rel=1e-14)


@needs_ref
def test_openbf_two_element_windkessel_keeps_total_resistance(tmp_path):
    path = REF / 'alastruey2007_circle_of_willis' / 'openBF_circle_of_willis.yaml'
    case = import_openbf(path, _sorted_inlet(path, tmp_path))
    import yaml
    cfg = {v['label']: v for v in yaml.safe_load(path.read_text())['network']}
    vessels = {v.name: v for v in case.vessels}
    for o in case.outlets:
        src, v = cfg[o.vessel], vessels[o.vessel]
        z0 = characteristic_impedance(v.wall.E, v.wall.thickness, v.radius_distal, 1060.0)
        assert o.kind == 'windkessel3' and o.C == src['Cc']
        assert o.R1 == pytest.approx(z0, rel=1e-12)
        assert o.R1 + o.R2 == pytest.approx(src['R1'], rel=1e-12)
    assert {v.profile.gamma for v in case.vessels} == {9.0}   # the 'gamma profile' key


@needs_ref
def test_openbf_matthys_terminals_are_resistances():
    path = REF / 'matthys2007_37artery' / 'openBF_invitro_model.yaml'
    case = import_openbf(path)
    import yaml
    cfg = {v['label']: v for v in yaml.safe_load(path.read_text())['network']}
    assert len(case.outlets) == 16
    for o in case.outlets:
        assert (o.kind, o.R1) == ('resistance', cfg[o.vessel]['R1'])
    assert (case.blood.density, case.blood.viscosity) == (1050.0, 2.5e-3)


def test_characteristic_impedance_is_rho_c_over_a():
    # c0 = sqrt(E h / (2 rho R (1 - nu^2))) = sqrt(7e5 * 3e-4 / (2 * 1060 * 3e-3 * 0.75))
    c0 = math.sqrt(7e5 * 3e-4 / (2 * 1060 * 3e-3 * 0.75))
    assert characteristic_impedance(7e5, 3e-4, 3e-3, 1060.0) == pytest.approx(
        1060 * c0 / (math.pi * 9e-6), rel=1e-14)


def _openbf_file(tmp_path, extra):
    (tmp_path / 'x_inlet.dat').write_text('0 1e-6\n0.3 5e-6\n0.6 2e-6\n1.0 1e-6\n')
    path = tmp_path / 'x.yaml'
    path.write_text('project_name: x\nblood: {rho: 1060, mu: 0.004}\nnetwork:\n'
                    '  - {label: a, sn: 1, tn: 2, L: 0.1, E: 4.0e+5, R0: 0.01, '
                    'R1: 1.0e+7, R2: 1.0e+8, Cc: 1.0e-8' + extra + '}\n')
    return path


@pytest.mark.parametrize('extra, message', [
    (', visco-elastic: true', r"network\[0\] \(label 'a'\)\.visco-elastic: unknown or "
                              'unsupported'),
    (', E2: 1', r'\.E2: unknown'),
])
def test_openbf_unsupported_keys(tmp_path, extra, message):
    with pytest.raises(ValueError, match=message):
        import_openbf(_openbf_file(tmp_path, extra))


def test_openbf_synthetic_single_vessel(tmp_path):
    case = import_openbf(_openbf_file(tmp_path, ''))
    (v,) = case.vessels
    assert v.wall.thickness == pytest.approx(avolio_thickness(0.01))
    assert case.inlets[0].period == 1.0 and case.outlets[0].R2 == 1.0e8


def test_openbf_missing_inlet(tmp_path):
    path = _openbf_file(tmp_path, '')
    (tmp_path / 'x_inlet.dat').unlink()
    with pytest.raises(ValueError, match='inlet_file: no inlet file found'):
        import_openbf(path)


# ---- svOneDSolver ------------------------------------------------------------------------

@needs_ref
def test_svoned_bifurcation_resistance_conversion():
    case = import_svoned(SV1D / 'svOneD_bifurcation_R.in')
    parent, d1, d2 = case.vessels
    # areas 2.32352192659501 / 1.13097335529233 cm^2 are pi r^2 with r = 0.86 / 0.60 cm
    assert parent.radius_proximal == pytest.approx(8.6e-3, rel=1e-12)
    assert d1.radius_distal == pytest.approx(6.0e-3, rel=1e-12)
    assert (parent.length, d1.length) == (pytest.approx(0.086), pytest.approx(0.085))
    assert [(v.source, v.target) for v in case.vessels] == [('0', '1'), ('1', '3'), ('1', '2')]
    assert parent.elements == 25                       # 50 linear -> 25 quadratic elements
    for o in case.outlets:                             # R = 991.36 dyn s/cm^5
        assert (o.kind, o.R1, o.venous_pressure) == ('resistance', pytest.approx(9.9136e7), 0.0)
    assert (case.blood.density, case.blood.viscosity) == (pytest.approx(1060.0),
                                                          pytest.approx(4.0e-3))
    inlet = case.inlets[0]                             # steady 7.985 cm^3/s
    np.testing.assert_allclose(inlet.values, 7.985e-6, rtol=1e-12)
    assert inlet.period == 1.0 and len(inlet.t) >= 4
    w = parent.wall                                    # OLUFSEN 1e15 -20 1e9 (cgs): rigid
    assert (w.kind, w.k1, w.k2, w.k3) == ('olufsen', pytest.approx(1e14), pytest.approx(-2000.0),
                                          pytest.approx(1e8))


@needs_ref
def test_svoned_bifurcation_analytic_pressures_from_si_values():
    """The deck's analytic pressures, recomputed from the converted SI values.

    Poiseuille drops 8 mu L Q / (pi r^4) and the outlet pressure R Q equal the deck's stated
    cgs pressures times 0.1.
    """
    case = import_svoned(SV1D / 'svOneD_bifurcation_R.in')
    parent, d1, _ = case.vessels
    mu, q = case.blood.viscosity, case.inlets[0].values[0]

    def drop(v, flow):
        return 8 * mu * v.length * flow / (math.pi * v.radius_proximal ** 4)

    p1_out = case.outlets[0].R1 * q / 2
    p1_in = p1_out + drop(d1, q / 2)
    p0_in = p1_in + drop(parent, q)
    # deck: P_0_in 3997.46433, P_1_in 3984.67701, P_1_out 3958.0048 dyn/cm^2 (given to 8
    # digits; Q_1 = 3.9925 is rounded, hence rtol 1e-6)
    np.testing.assert_allclose([p0_in, p1_in, p1_out],
                               [399.746433, 398.467701, 395.80048], rtol=1e-6)


@needs_ref
def test_svoned_rcr_bifurcation_matches_openbf_ibif():
    case = import_svoned(SV1D / 'svOneD_bifurcation_RCR.in')
    ibif = import_openbf(REF / 'boileau2015_ibif' / 'openBF_ibif.yaml')
    for a, b in zip(case.outlets, ibif.outlets):       # cgs 681.23 / 3.6664e-5 / 3.1013e4
        assert (a.kind, a.R1, a.C, a.R2) == (b.kind, pytest.approx(b.R1), pytest.approx(b.C),
                                             pytest.approx(b.R2))
    w = case.vessels[0].wall
    assert (w.k1, w.k2, w.k3, w.reference_pressure) == (
        pytest.approx(2e6), pytest.approx(-2252.67), pytest.approx(8.65e4), pytest.approx(1e4))
    assert case.vessels[0].profile.gamma == 9.0
    inlet = case.inlets[0]
    assert inlet.period == pytest.approx(1.087) and len(inlet.t) == 256
    # README: Xiao inflow mean about 7.52 ml/s
    mean = np.trapezoid(inlet.values, inlet.t) / inlet.period
    assert mean == pytest.approx(7.52e-6, rel=5e-3)
    assert case.solver.dt == 0.001087 and case.solver.cycles == 2


@needs_ref
@pytest.mark.parametrize('deck, kind, R1, p_ven', [
    ('svOneD_tube_r.in', 'resistance', 1.0e7, 0.0),            # R = 100 dyn s/cm^5
    ('svOneD_tube_pressure.in', 'resistance', 0.0, 1000.0),    # P = 10000 dyn/cm^2
    ('svOneD_bifurcation_P.in', 'resistance', 0.0, 400.0),     # P = 4000 dyn/cm^2
    ('svOneD_tube_rcr.in', 'windkessel3', 5.0e6, 0.0),         # Rp = 50 dyn s/cm^5
])
def test_svoned_outlets(deck, kind, R1, p_ven):
    case = import_svoned(SV1D / deck)
    for o in case.outlets:
        assert (o.kind, o.R1, o.venous_pressure) == (kind, pytest.approx(R1),
                                                     pytest.approx(p_ven))


@needs_ref
def test_svoned_tube_r_analytic_outlet_pressure():
    # README: Q = 100 cm^3/s, P_out = Q R = 10000 dyn/cm^2 = 1000 Pa
    case = import_svoned(SV1D / 'svOneD_tube_r.in')
    assert case.inlets[0].values[0] * case.outlets[0].R1 == pytest.approx(1000.0)


@needs_ref
@pytest.mark.parametrize('deck, message', [
    ('svOneD_tube_stenosis_r.in', r"line 17: SEGMENT seg1: loss type STENOSIS is a scenario "
                                  r"action.*--scenario"),
    ('svOneD_tube_pressure_wave.in', r"SOLVEROPTIONS: inlet type 'PRESSURE_WAVE'"),
])
def test_svoned_unsupported_reference_decks(deck, message):
    with pytest.raises(ValueError, match=message):
        import_svoned(SV1D / deck)


DECK = """MODEL m_
NODE 0 0 0 0
NODE 1 0 0 10
SEGMENT seg0 0 10.0 50 0 1 1.0 1.0 0.0 MAT1 NONE 0.0 0 0 RESISTANCE OUT
DATATABLE IN LIST
0.0 1.0
0.3 5.0
0.6 2.0
1.0 1.0
ENDDATATABLE
DATATABLE OUT LIST
0.0 100.0
ENDDATATABLE
SOLVEROPTIONS 0.001 10 2000 2 IN FLOW 1.0e-8 1 1
MATERIAL MAT1 LINEAR 1.06 0.04 0.0 2.0 1.0e6
"""


def test_svoned_linear_material_and_time_varying_inlet(tmp_path):
    path = tmp_path / 'd.in'
    path.write_text(DECK)
    case = import_svoned(path)
    w = case.vessels[0].wall
    assert (w.kind, w.k1, w.k2, w.k3) == ('olufsen', 0.0, 0.0, pytest.approx(1.0e5))
    np.testing.assert_allclose(case.inlets[0].values, [1e-6, 5e-6, 2e-6, 1e-6], rtol=1e-12)
    assert case.solver.cycles == 2                     # 2000 steps x 1 ms over T = 1 s


@pytest.mark.parametrize('edit, message', [
    (('MATERIAL MAT1 LINEAR', 'MATERIAL MAT1 FUNG'), "MATERIAL MAT1: type 'FUNG'"),
    (('RESISTANCE OUT', 'CORONARY OUT'), "boundary type 'CORONARY'"),
    (('RESISTANCE OUT', 'RESISTANCE NOPE'), "DATATABLE 'NOPE' is not defined"),
    (('MODEL m_', 'COUPLING ON DIR 1'), "card 'COUPLING' is not supported"),
    (('NODE 1 0 0 10', 'NODE 1 0 0'), 'NODE has 3 fields, expected 4'),
    (('0.0 100.0\nENDDATATABLE', '0.0 100.0\n'), 'has no ENDDATATABLE'),
    (('0.0 1.0\n0.3', '0.1 1.0\n0.3'), 'starts at t = 0'),
])
def test_svoned_errors_name_card(tmp_path, edit, message):
    path = tmp_path / 'd.in'
    path.write_text(DECK.replace(*edit))
    with pytest.raises(ValueError, match=re.escape(message)):
        import_svoned(path)


def test_svoned_joint_mismatch(tmp_path):
    deck = DECK.replace('SEGMENT seg0', 'JOINT J0 1 IN0 OUT0\nJOINTINLET IN0 1 0\n'
                        'JOINTOUTLET OUT0 1 1\nSEGMENT seg0')
    deck = deck.replace('RESISTANCE OUT', 'NOBOUND NONE') + (
        'SEGMENT seg1 1 10.0 50 2 3 1.0 1.0 0.0 MAT1 NONE 0.0 0 0 RESISTANCE OUT\n')
    path = tmp_path / 'd.in'
    path.write_text(deck)
    with pytest.raises(ValueError, match='JOINT J0: its segments do not meet at one node'):
        import_svoned(path)


# ---- shipped tables ----------------------------------------------------------------------

def test_resample_periodic_is_closed_and_exact_on_linear_pieces():
    t = np.array([0.0, 0.25, 0.5, 1.0])
    q = np.array([0.0, 1.0, 0.0, 0.0])
    tn, qn = resample_periodic(t, q, 1.0, intervals=8)
    np.testing.assert_allclose(tn, np.linspace(0, 1, 9))
    np.testing.assert_allclose(qn, [0, 0.5, 1, 0.5, 0, 0, 0, 0, 0], atol=1e-15)


@needs_ref
def test_shipped_cases_are_regenerated_identically(tmp_path):
    """config/cases/data and the imported networks are what the generator writes."""
    cases = ROOT / 'config' / 'cases'
    shutil.copy(cases / 'aortic_bifurcation.yaml', tmp_path)
    build_shipped([str(REF), str(tmp_path)])
    generated = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob('*') if p.is_file())
    assert generated
    for rel in generated:
        assert (tmp_path / rel).read_text() == (cases / rel).read_text(), rel


@needs_ref
def test_shipped_adan56_is_benchmark6():
    """ADAN56 as Boileau (2015) benchmark 6 prescribes it (section 4.6, Table XI).

    rho = 1040 kg/m^3 (not openBF's 1060), mu = 4 mPa s, Poiseuille profile, E = 225 kPa
    with the radii at 10 kPa, Pout = 0, and the inflow with its back-flow dip: -21.0178 ml/s
    at t = 0.437555 s and +5.25444 ml/s at 0.515992 s (the STARFiSh transcription; openBF's
    inlet file writes -2.10178e-55 and 5.25444e-66 there). Mean inflow 112.41 ml/s.
    """
    case = load_case(ROOT / 'config' / 'cases' / 'adan56.yaml')
    assert (case.blood.density, case.blood.viscosity) == (1040.0, 4e-3)
    assert len(case.vessels) == 77
    assert all(v.wall.E == 225e3 and v.wall.reference_pressure == 1e4 for v in case.vessels)
    assert all(v.profile.kind == 'polynomial' and v.profile.gamma == 2.0 for v in case.vessels)
    assert all(o.venous_pressure == 0.0 for o in case.outlets)
    # the benchmark's three definitions: total-pressure junctions (eqs 7-8), momentum flux
    # Q^2/A with the Poiseuille friction (eq 2), eq 17 thickness at the local radius
    assert case.solver.junction_pressure == 'total'
    assert {v.profile.alpha for v in case.vessels} == {1.0}
    assert {v.wall.thickness_law for v in case.vessels} == {(0.2802, -505.3, 0.1324, -11.14)}
    inlet = case.inlets[0]
    t, q = np.array(inlet.t), np.array(inlet.values)
    assert np.interp(0.437555, t, q) == pytest.approx(-21.0178e-6, rel=2e-2)
    assert np.interp(0.515992, t, q) == pytest.approx(5.25444e-6, rel=5e-2)
    openbf = np.loadtxt(REF / 'boileau2015_adan56' / 'openBF_adan56_inlet.dat')
    assert openbf[17, 1] == pytest.approx(-2.10178e-55)       # the corrupted exponent
    assert np.trapezoid(q, t) / inlet.period == pytest.approx(112.41e-6, rel=1e-3)
