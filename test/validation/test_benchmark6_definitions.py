"""The three definitions of Boileau et al. (2015) benchmark 6 in the case format and the solver.

A momentum-flux coefficient set apart from the friction (``profile.alpha``), a wall thickness
that varies along a vessel (``wall.thickness_law`` at the local radius, or ``thickness`` /
``thickness_distal``) evaluated at every node, and total-pressure junctions, as
``config/cases/adan56.yaml`` writes them.
"""
import dataclasses
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hemo_ros.case import (
    BOILEAU_THICKNESS_LAW,
    Profile,
    Wall,
    dump_case,
    load_case,
    without_source,
)
from hemo_ros.cohort.modifiers import diameter
from hemo_ros.laws.profiles import profile_coefficients
from hemo_ros.oned.assembly import SystemReference
from hemo_ros.oned.network import A_, P_, Q_, NetworkMesh
from hemo_ros.oned.simulation import Simulation
from hemo_ros.oned.walls import WallSet, reference_radius

from cases1d import reference_file, tube

ADAN56 = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'adan56.yaml'


def _eq17(r: np.ndarray) -> np.ndarray:
    """Boileau (2015) eq 17, h = r (a e^{b r} + c e^{d r}) [m], written out here."""
    return r * (0.2802 * np.exp(-505.3 * r) + 0.1324 * np.exp(-11.14 * r))


@pytest.mark.parametrize('kind, gamma', [('polynomial', 2.0), ('polynomial', 9.0),
                                         ('parabolic', 2.0), ('flat', 9.0)])
def test_alpha_replaces_the_momentum_flux_coefficient_only(kind, gamma):
    nu, period = 4e-3 / 1040.0, 0.827
    own = profile_coefficients(Profile(kind, gamma), nu, period)
    for alpha in (1.0, 1.2):
        got = profile_coefficients(Profile(kind, gamma, alpha), nu, period)
        assert got.delta == alpha
        assert (got.k0, got.k1) == (own.k0, own.k1)
    if kind != 'flat':
        assert own.delta == pytest.approx((gamma + 2.0) / (gamma + 1.0), rel=1e-15)
        assert own.k0 == pytest.approx(2.0 * np.pi * nu * (gamma + 2.0), rel=1e-15)


def _residual(alpha: float | None) -> tuple[Simulation, np.ndarray]:
    """Residual of the first step of a tapered tube at a trial state with flow."""
    case = tube(elements=6, profile=Profile('polynomial', 2.0, alpha), initial_pressure=1.0e4)
    v = case.vessels[0]
    case = dataclasses.replace(case, vessels=(dataclasses.replace(v, radius_distal=2.4e-3),))
    sim = Simulation(case)
    ref = SystemReference(sim)
    ctx = ref.context(sim.dt)
    x = sim.x.copy()
    nn = sim.mesh.nnodes
    x[3 * np.arange(nn) + Q_] = 5e-6 * (1.0 + 0.5 * np.sin(np.arange(nn)))
    x[3 * np.arange(nn) + A_] *= 1.0 + 1e-2 * np.cos(np.arange(nn))
    return sim, ref.residual(x, ctx)[0]


def test_alpha_changes_the_momentum_rows_only_and_linearly():
    """r(alpha) of the interior rows: mass and tube-law rows independent of alpha, momentum
    rows affine in alpha (alpha multiplies d(q^2/A)/dz only), at 4/3 equal to the profile's."""
    sim, r_own = _residual(None)
    r = {a: _residual(a)[1] for a in (1.0, 1.2, 4.0 / 3.0)}
    inner = np.setdiff1d(np.arange(sim.mesh.nnodes), sim.bnd.end_nodes)
    for rows in (3 * inner + A_, 3 * inner + P_):
        np.testing.assert_array_equal(r[1.0][rows], r_own[rows])
    q = 3 * inner + Q_
    np.testing.assert_allclose(r[4.0 / 3.0][q], r_own[q], rtol=1e-14, atol=0.0)
    flux = r[1.0][q] - r_own[q]
    assert np.abs(flux).max() > 1e-3 * np.abs(r_own[q]).max()
    np.testing.assert_allclose(r[1.2][q] - r_own[q], flux * (1.2 - 4 / 3) / (1.0 - 4 / 3),
                               rtol=1e-9, atol=1e-12 * np.abs(flux).max())


def test_thickness_law_is_evaluated_at_the_local_radius_of_every_node():
    """adan56.yaml: h at every node is eq 17 at that node's reference radius, and so is the
    linear elastic stiffness E h / (R (1 - nu^2)); aortic arch I runs from 1.769 mm to
    1.490 mm (1.632 mm at its mean radius, the thickness of the case before); along the 39
    tapered vessels h changes by up to 29 % of its mean-radius value."""
    case = load_case(ADAN56)
    assert BOILEAU_THICKNESS_LAW == (0.2802, -505.3, 0.1324, -11.14)
    assert all(v.wall.thickness_law == BOILEAU_THICKNESS_LAW for v in case.vessels)
    mesh = NetworkMesh(case)
    R = reference_radius(case, mesh)
    walls = WallSet(case, mesh)
    np.testing.assert_allclose(walls.thickness, _eq17(R), rtol=1e-14)
    (idx, law), = walls.groups
    E, nu = 225e3, 0.5
    np.testing.assert_allclose(law.stiffness, E * _eq17(R[idx]) / (R[idx] * (1 - nu ** 2)),
                               rtol=1e-14)
    arch = mesh.node_vessel == 0
    assert walls.thickness[arch][[0, -1]] == pytest.approx([1.7694e-3, 1.4897e-3], rel=1e-4)
    assert case.vessels[0].wall.thickness == pytest.approx(1.6316e-3, rel=1e-4)
    tapered = [v for v in case.vessels if v.radius_proximal != v.radius_distal]
    spread = [(_eq17(v.radius_proximal) - _eq17(v.radius_distal)) / v.wall.thickness
              for v in tapered]
    assert len(tapered) == 39 and 0.28 < max(spread) < 0.30     # subclavian_R_II: 29 %


def test_thickness_at_the_vessel_ends_matches_the_starfish_transcription():
    """The STARFiSh transcription of benchmark 6 (Fossan/Hellevik, co-authors of the
    benchmark) gives each vessel's wallThickness at its proximal radius: our proximal nodes
    agree to 1.0e-8 relative (measured), the rounding of the radii (shipped to 10 digits,
    against STARFiSh's 12: 2e-8), where the mean-radius thickness of the case before was up
    to 11.9 % off."""
    root = ET.parse(reference_file(
        'boileau2015_adan56/starfish_adan56_benchmark2015_template.xml')).getroot()
    starfish = {v.get('name'): float(v.find('compliance/wallThickness').text)
                for v in root.iter('vessel')}
    case = load_case(ADAN56)
    mesh = NetworkMesh(case)
    walls = WallSet(case, mesh)
    first = {v.name: walls.thickness[mesh.node_vessel == i][0]
             for i, v in enumerate(case.vessels)}
    assert set(starfish) == set(first) and len(first) == 77
    err = max(abs(first[n] / starfish[n] - 1.0) for n in first)
    assert err < 3e-8, err


def test_linear_thickness_between_proximal_and_distal_values():
    case = tube(elements=5, wall=Wall(E=7e5, thickness=3e-4, thickness_distal=2e-4,
                                      reference_pressure=10.9e3))
    mesh = NetworkMesh(case)
    z = mesh.vessels['v'].z
    walls = WallSet(case, mesh)
    np.testing.assert_allclose(walls.thickness, 3e-4 - 1e-4 * z / 0.126, rtol=1e-14)
    uniform = WallSet(tube(elements=5), mesh)
    np.testing.assert_array_equal(uniform.thickness, 3e-4)


def test_round_trip_of_alpha_and_varying_thickness(tmp_path):
    case = tube(elements=3, profile=Profile('flat', alpha=1.1),
                wall=Wall(E=7e5, thickness=3e-4, thickness_distal=2.5e-4),
                inlet=((0.0, 0.25, 0.5, 1.0), (5e-6, 9e-6, 7e-6, 5e-6)), period=1.0)
    dump_case(case, tmp_path / 'a.yaml')
    assert without_source(load_case(tmp_path / 'a.yaml')) == case
    law = load_case(ADAN56)
    dump_case(law, tmp_path / 'b.yaml')
    text = (tmp_path / 'b.yaml').read_text()
    assert 'thickness_law' in text and 'thickness:' not in text and 'alpha: 1.0' in text
    assert without_source(load_case(tmp_path / 'b.yaml')) == without_source(law)


def test_diameter_modifier_keeps_the_thickness_law_relative_to_the_radius():
    """cohort ``diameter``: radii x 1.1 and the law rescaled, so every node's h x 1.1."""
    case = load_case(ADAN56)
    wider = diameter(case, 1.1)
    h = WallSet(case, NetworkMesh(case)).thickness
    np.testing.assert_allclose(WallSet(wider, NetworkMesh(wider)).thickness, 1.1 * h,
                               rtol=1e-13)
