"""Case schema: the frozen dataclasses a case file becomes, and the names and keys it may use.

Everything here is plain data: the solver imports it, it imports nothing of the solver. The
names of the models (wall kinds, blood laws and their parameters, outlet and inlet kinds)
are listed here; the solver's registries (``hemo_ros.laws.wall.WALL_MODELS``,
``hemo_ros.laws.blood.BLOOD_MODELS``) implement them, and
``test/package/test_architecture.py`` checks that the two agree. All values are SI (m, s, kg, Pa,
m^3/s). The keys, units, defaults and errors are listed in ``docs/case-file.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class Blood:
    """Blood properties: density [kg/m^3], dynamic viscosity [Pa s], rheology model."""

    density: float = 1060.0
    viscosity: float = 4.0e-3
    model: str = 'newtonian'
    # (name, value) pairs of the non-Newtonian law's parameters, SI units; names as in
    # hemo_ros.laws.blood.model_parameters(model), unset ones keep their defaults.
    parameters: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Profile:
    """A priori axial velocity profile: 'flat', 'parabolic' or 'polynomial' (order gamma).

    The profile sets both the friction K_R and the momentum-flux (Coriolis) coefficient;
    ``alpha`` [-], when given, replaces the latter only (e.g. Poiseuille friction with
    alpha = 1, as in benchmark 6 of Boileau et al. 2015).
    """

    kind: str = 'polynomial'
    gamma: float = 9.0
    alpha: Optional[float] = None   # momentum-flux coefficient [-]; None: the profile's own


@dataclass(frozen=True)
class WallLayer:
    """One layer of a layered (media + adventitia) wall, innermost first."""

    thickness: float                # [m]
    E: float                        # long-term (relaxed) Young's modulus [Pa]
    poisson: float = 0.5
    tau_sigma: float = 0.0          # SLS relaxation times [s] (0: elastic)
    tau_epsilon: float = 0.0
    prony_moduli: tuple[float, ...] = ()   # Maxwell-element moduli E_n [Pa]
    prony_rates: tuple[float, ...] = ()    # their relaxation rates beta_n [1/s]


@dataclass(frozen=True)
class Wall:
    """Tube law of one vessel.

    kind 'linear_elastic': p = p_ref + E h / (R_ref (1 - nu^2)) (sqrt(A/A_ref) - 1), the
    radius given for the vessel being R_ref, the lumen radius at ``reference_pressure``.
    Other kinds ('kelvin_voigt', 'sls', 'prony', 'two_layer', 'gent') are documented in
    hemo_ros.laws and use the extra fields below.
    kind 'olufsen': p = p_ref + 4/3 (k1 exp(k2 R_ref) + k3) (1 - sqrt(A_ref/A))
    (Olufsen 2000), k1 [Pa], k2 [1/m], k3 [Pa].
    kind 'exponential': p = p_ref exp(beta (sqrt(A/A_ref) - 1)) above p_ref, beta = E h /
    (R_ref (1 - nu^2)) / p_ref (Hayashi 1980; the linear law's stiffness at p_ref > 0,
    stiffening with pressure), the linear law below p_ref; the same keys as 'linear_elastic'.
    The thickness may vary along the vessel (:meth:`thickness_at`): linearly from
    ``thickness`` at z = 0 to ``thickness_distal`` at z = length, or by the law
    ``thickness_law`` of the local reference radius (``thickness`` then holds its value at
    the mean radius).
    """

    kind: str = 'linear_elastic'
    E: float = 0.0                  # Young's modulus [Pa]
    thickness: float = 0.0          # wall thickness h [m]
    poisson: float = 0.5            # Poisson ratio [-]
    reference_pressure: float = 0.0  # pressure at which the radius is given [Pa]
    k1: float = 0.0
    k2: float = 0.0
    k3: float = 0.0
    wall_viscosity: float = 0.0     # Kelvin-Voigt wall viscosity phi [Pa s]
    tau_sigma: float = 0.0          # standard linear solid relaxation times [s]
    tau_epsilon: float = 0.0
    prony_moduli: tuple[float, ...] = ()   # generalised Maxwell moduli E_n [Pa]
    prony_rates: tuple[float, ...] = ()    # relaxation rates beta_n [1/s]
    layers: tuple[WallLayer, ...] = ()     # two-layer wall (media, adventitia)
    shear_modulus: float = 0.0      # Gent hyperelastic G [Pa]
    jm: float = 0.0                 # Gent limiting chain extensibility J_m [-]
    thickness_distal: Optional[float] = None   # h at z = length [m]; None: uniform
    # (a, b [1/m], c, d [1/m]) of h = r (a e^{b r} + c e^{d r}) at the local radius r; ()
    thickness_law: tuple[float, ...] = ()

    def thickness_at(self, radius: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Wall thickness h [m] at reference radius ``radius`` [m], fraction ``s`` of length.

        References
        ----------
        Boileau E. et al. (2015) Int. J. Numer. Meth. Biomed. Eng. 31:e02732, eq 17 (the
        form of ``thickness_law``; its coefficients are :data:`BOILEAU_THICKNESS_LAW`).
        """
        r, s = np.asarray(radius, dtype=float), np.asarray(s, dtype=float)
        if self.thickness_law:
            a, b, c, d = self.thickness_law
            return r * (a * np.exp(b * r) + c * np.exp(d * r))
        h1 = self.thickness if self.thickness_distal is None else self.thickness_distal
        return np.full_like(r, self.thickness) + (h1 - self.thickness) * s


@dataclass(frozen=True)
class Vessel:
    """One arterial segment from node ``source`` to node ``target`` (graph node ids)."""

    name: str
    length: float                   # [m]
    radius_proximal: float          # lumen radius at z = 0, at the wall reference pressure [m]
    radius_distal: float            # lumen radius at z = length [m]
    elements: int                   # number of quadratic 3-node elements
    source: str
    target: str
    wall: Wall
    profile: Profile = field(default_factory=Profile)
    model: str = '1d'               # '1d' or 'axisymmetric' (u(r, z) on 9-node elements)
    radial_elements: int = 8        # axisymmetric model: elements across the radius

    def radius_at(self, s: np.ndarray) -> np.ndarray:
        """Reference radius [m] at fraction ``s`` [-] of the length (linear taper)."""
        return self.radius_proximal + (self.radius_distal - self.radius_proximal) * np.asarray(s)

    def walls_at(self, s: np.ndarray) -> list[Wall]:
        """The wall at fractions ``s`` [-] of the length, each with its own thickness.

        Uniform, linear from ``thickness`` to ``thickness_distal``, or ``thickness_law`` at
        the local reference radius (Boileau et al. 2015 eq 17; openBF evaluates its default
        h0 per cell the same way).
        """
        w = self.wall
        if not w.thickness_law and w.thickness_distal is None:
            return [w] * len(s)
        return [replace(w, thickness=float(h)) for h in w.thickness_at(self.radius_at(s), s)]


@dataclass(frozen=True)
class Inlet:
    """Prescribed periodic inlet waveform at the ``source`` end of ``vessel``.

    kind 'flow': values are flow rate [m^3/s]; kind 'velocity': cross-section mean
    velocity [m/s]. ``t`` [s] starts at 0; ``period`` [s] is one cardiac cycle.
    """

    vessel: str
    t: tuple[float, ...]
    values: tuple[float, ...]
    period: float
    kind: str = 'flow'
    scale: float = 1.0


@dataclass(frozen=True)
class Outlet:
    """Terminal boundary at the ``target`` end of ``vessel``.

    kind 'windkessel3': R1 [Pa s/m^3] in series with (C [m^3/Pa] parallel R2);
    'resistance': p - venous_pressure = R1 q; 'non_reflecting': no incoming wave;
    'flow' (built by code, not case files): flow set from outside each step, to couple
    another model such as an axisymmetric vessel.
    """

    vessel: str
    kind: str = 'windkessel3'
    R1: float = 0.0
    C: float = 0.0
    R2: float = 0.0
    venous_pressure: float = 0.0    # [Pa]


@dataclass(frozen=True)
class Probe:
    """Named output location: ``at`` is the fraction (0..1) of the vessel length."""

    name: str
    vessel: str
    at: float


@dataclass(frozen=True)
class SolverSettings:
    """Time stepping and Newton settings."""

    dt: float = 1.0e-3              # [s]
    theta: float = 0.5              # 0.5 = Crank-Nicolson
    time_scheme: str = 'theta'      # 'theta' (theta rule), 'bdf2' (L-stable) or 'galerkin' (cG(1))
    cycles: int = 20                # maximum number of cardiac cycles
    min_cycles: int = 2
    periodic_tol: float = 1.0e-3    # relative cycle-to-cycle change that ends the run
    # absolute beat-to-beat pressure change [Pa] that ends the run instead (openBF's
    # convergence_tolerance); None: periodic_tol decides
    periodic_pressure_tol: Optional[float] = None
    newton_tol: float = 1.0e-6      # scaled residual (update: its square root); ~0.1 Pa
    max_newton: int = 12
    junction_pressure: str = 'static'   # 'static' or 'total' (p + rho u^2 / 2)
    initial_pressure: Optional[float] = None  # [Pa]; None: estimated from the outlets
    # modified Newton: keep the factorised tangent while it converges
    reuse_jacobian: bool = True


@dataclass(frozen=True)
class Activation:
    """Two-Hill activation of a heart chamber (Regazzoni et al. 2022; svZeroDSolver ``two_hill``).

    a(t) = k g1 / (1 + g1) / (1 + g2), g_i = (t_c / tau_i)^m_i with t_c the time since the
    onset ``t_shift`` [s] within the beat; k normalises the peak to 1. The times are those of
    the case's ``period``; at another heart rate they scale as sqrt(RR) (Bazett 1920).
    """

    t_shift: float                  # onset within the beat [s]
    tau1: float                     # contraction time constant [s]
    tau2: float                     # relaxation time constant [s]
    m1: float                       # contraction steepness [-]
    m2: float                       # relaxation steepness [-]


@dataclass(frozen=True)
class Chamber:
    """Time-varying elastance chamber: p = (E_pass + E_act a(t)) (V - V_rest)."""

    name: str
    E_pass: float                   # passive elastance [Pa/m^3]
    E_act: float                    # active (peak added) elastance [Pa/m^3]
    V_rest: float                   # volume at zero pressure [m^3]
    activation: Activation
    initial_volume: float           # [m^3]
    side: str = 'left'              # 'left' or 'right' heart (contractility actions)


@dataclass(frozen=True)
class Valve:
    """Heart valve from node ``upstream`` to node ``downstream``: a smoothed diode.

    Open resistance R_min / (1 - stenosis)^2 (orifice area lost), closed conductance
    1/R_max + regurgitation / R_min (the share of the open conductance that leaks back, at
    most MAX_REGURGITATION: 0.005 on the adult's aortic valve is a regurgitant fraction of
    about 37 %).
    """

    name: str
    upstream: str
    downstream: str
    R_min: float                    # open resistance [Pa s/m^3]
    R_max: float                    # closed resistance [Pa s/m^3]
    stenosis: float = 0.0           # fraction of the orifice area lost [-], 0 <= s < 1
    regurgitation: float = 0.0      # backflow conductance / open conductance [-]


@dataclass(frozen=True)
class Compartment:
    """Lumped vessel (svZeroDSolver ``BloodVesselCRL``): C at ``upstream``, R and L onwards.

    C dp_up/dt = q_in - q, L dq/dt = p_up - p_down - R q; its volume is V0 + C p_up.
    """

    name: str
    upstream: str
    downstream: str
    R: float                        # [Pa s/m^3]
    C: float                        # [m^3/Pa]
    L: float = 0.0                  # [Pa s^2/m^3]
    V0: float = 0.0                 # unstressed volume [m^3]
    initial_pressure: float = 0.0   # at ``upstream`` [Pa]
    initial_flow: float = 0.0       # through R and L [m^3/s]


@dataclass(frozen=True)
class Circulation:
    """Heart and lumped circulation joined to the 1D arteries in one implicit system.

    A node is named by a chamber, by a compartment's ``upstream``, or by a 1D vessel (its
    proximal end, fed by a valve); ``drain`` is the node that every 1D Windkessel outlet
    empties into (its venous pressure then follows from the solution).
    """

    period: float                   # heart period [s] at which the activations are given
    chambers: tuple[Chamber, ...] = ()
    valves: tuple[Valve, ...] = ()
    compartments: tuple[Compartment, ...] = ()
    drain: str = ''
    peripheral_volume: float = 0.0  # unstressed volume of the Windkessel beds [m^3]
    valve_smoothing: float = 1.0    # pressure width of the valves' smoothed switch [Pa]
    probes: tuple[str, ...] = ()    # chambers and compartments recorded by ``hemo-sim run``


@dataclass(frozen=True)
class Case:
    """A complete simulation case."""

    name: str
    blood: Blood
    vessels: tuple[Vessel, ...]
    inlets: tuple[Inlet, ...]
    outlets: tuple[Outlet, ...]
    probes: tuple[Probe, ...] = ()
    solver: SolverSettings = field(default_factory=SolverSettings)
    description: str = ''
    source_path: str = ''
    pwv_probes: tuple[str, ...] = ()    # (near, far) probe names for the pulse wave velocity
    circulation: Optional[Circulation] = None   # heart and closed loop (no inlets then)


# ---------------------------------------------------------------------------------------
# Names and keys of the case file
# ---------------------------------------------------------------------------------------

PROFILE_TYPES = ('polynomial', 'parabolic', 'flat')
INLET_TYPES = ('flow', 'velocity')
OUTLET_TYPES = ('windkessel3', 'resistance', 'non_reflecting')
JUNCTION_PRESSURES = ('static', 'total')

# Plausible SI ranges: a value outside them is almost always a unit mistake (mm for m,
# kPa for Pa, cgs for SI), so it is rejected with a hint instead of simulated.
RADIUS_RANGE = (1.0e-4, 0.05)           # [m]
LENGTH_MAX = 2.0                        # [m]
E_RANGE = (1.0e4, 1.0e8)                # [Pa]
THICKNESS_RANGE = (1.0e-5, 5.0e-3)      # [m]
DENSITY_RANGE = (900.0, 1200.0)         # [kg/m^3]
VISCOSITY_RANGE = (1.0e-4, 0.1)         # [Pa s]
REFERENCE_PRESSURE_RANGE = (-2.0e4, 5.0e4)  # [Pa]
RESISTANCE_RANGE = (1.0e5, 1.0e13)      # [Pa s/m^3], for non-zero resistances
COMPLIANCE_RANGE = (1.0e-14, 1.0e-6)    # [m^3/Pa]
PERIODIC_TOL = 0.01                     # first/last inlet value mismatch, fraction of peak
DT_MIN = 1.0e-6                         # [s]: below, a run of one beat takes hours
DT_MAX_FRACTION = 0.1                   # dt at most this fraction of every inlet period
MAX_ELEMENTS = 20_000                   # per vessel (1e6 needed 7.9 GB and did not start)
MAX_RADIAL_ELEMENTS = 64                # axisymmetric vessels
#: Case and probe names: a file name and a CSV column / ROS name token (no separator,
#: comma, quote, space or newline).
NAME_PATTERN = r'[A-Za-z0-9_][A-Za-z0-9_.\-]*'
TIME_SCHEMES = ('theta', 'bdf2', 'galerkin')
VESSEL_MODELS = ('1d', 'axisymmetric')

#: Blood laws (``blood.model``) and the names ``blood.parameters`` may set for each [SI];
#: implemented by ``hemo_ros.laws.blood.BLOOD_MODELS``.
BLOOD_PARAMETERS: dict[str, tuple[str, ...]] = {
    'newtonian': (),
    'power_law': ('consistency', 'flow_index', 'shear_rate_min'),
    'carreau': ('mu_0', 'mu_inf', 'relaxation_time', 'power_index'),
    'carreau_yasuda': ('mu_0', 'mu_inf', 'relaxation_time', 'power_index', 'yasuda_exponent'),
    'cross': ('mu_0', 'mu_inf', 'relaxation_time', 'cross_exponent'),
    'casson': ('plastic_viscosity', 'yield_stress', 'regularisation'),
}
BLOOD_MODEL_NAMES = tuple(BLOOD_PARAMETERS)

#: h = r (a e^{b r} + c e^{d r}), r in m: Boileau et al. (2015) eq 17 (a = 0.2802,
#: b = -5.053 1/cm, c = 0.1324, d = -0.1114 1/cm; Avolio 1980's fit), openBF's default h0.
BOILEAU_THICKNESS_LAW = (0.2802, -505.3, 0.1324, -11.14)
THICKNESS_LAW_KEYS = ('a', 'b', 'c', 'd')

ELASTIC_KEYS = ('E', 'thickness', 'thickness_distal', 'thickness_law', 'poisson',
                'reference_pressure')
#: Wall kinds (``wall.type``) and their keys; implemented by the tube laws registered in
#: ``hemo_ros.laws.wall.WALL_MODELS``.
WALL_KEYS: dict[str, tuple[str, ...]] = {
    'linear_elastic': ELASTIC_KEYS,
    'exponential': ELASTIC_KEYS,
    'olufsen': ('k1', 'k2', 'k3', 'poisson', 'reference_pressure'),
    'kelvin_voigt': ELASTIC_KEYS + ('wall_viscosity',),
    'sls': ELASTIC_KEYS + ('tau_sigma', 'tau_epsilon'),
    'prony': ELASTIC_KEYS + ('prony_moduli', 'prony_rates'),
    'two_layer': ('layers', 'reference_pressure'),
    'gent': ('shear_modulus', 'E', 'jm', 'thickness', 'thickness_distal', 'thickness_law',
             'poisson', 'reference_pressure'),
}
WALL_TYPES = tuple(WALL_KEYS)
LAYER_KEYS = ('thickness', 'E', 'poisson', 'tau_sigma', 'tau_epsilon', 'prony_moduli',
              'prony_rates')
#: Defaults of the optional wall keys (the others are required for their kind).
WALL_DEFAULTS = {'poisson': 0.5, 'reference_pressure': 0.0, 'tau_sigma': 0.0,
                 'thickness_distal': None, 'thickness_law': (),
                 'shear_modulus': 0.0,
                 'tau_epsilon': 0.0, 'prony_moduli': (), 'prony_rates': ()}

SOLVER_KEYS = ('dt', 'theta', 'cycles', 'min_cycles', 'periodic_tol', 'periodic_pressure_tol',
               'newton_tol',
               'max_newton', 'junction_pressure', 'initial_pressure', 'reuse_jacobian',
               'time_scheme')
VESSEL_KEYS = ('name', 'source', 'target', 'length', 'radius', 'radius_proximal',
               'radius_distal', 'elements', 'element_length', 'profile', 'wall', 'model',
               'radial_elements')
INLET_KEYS = ('vessel', 'type', 'file', 'table', 'period', 'scale')
OUTLET_KEYS = {
    'windkessel3': ('vessel', 'type', 'R1', 'C', 'R2', 'venous_pressure'),
    'resistance': ('vessel', 'type', 'R1', 'venous_pressure'),
    'non_reflecting': ('vessel', 'type'),
}
PROBE_KEYS = ('name', 'vessel', 'at')
TOP_KEYS = ('name', 'description', 'blood', 'solver', 'wall_defaults', 'profile_defaults',
            'vessels', 'inlets', 'outlets', 'probes', 'pwv_probes', 'circulation')
CIRCULATION_KEYS = ('period', 'chambers', 'valves', 'compartments', 'drain',
                    'peripheral_volume', 'valve_smoothing', 'probes')
ACTIVATION_KEYS = ('t_shift', 'tau1', 'tau2', 'm1', 'm2')
CHAMBER_KEYS = ('name', 'E_pass', 'E_act', 'V_rest', 'activation', 'initial_volume', 'side')
VALVE_KEYS = ('name', 'upstream', 'downstream', 'R_min', 'R_max', 'stenosis', 'regurgitation')
COMPARTMENT_KEYS = ('name', 'upstream', 'downstream', 'R', 'C', 'L', 'V0', 'initial_pressure',
                    'initial_flow')
HEART_SIDES = ('left', 'right')
MAX_REGURGITATION = 0.02   # leak / open conductance; 0.05 (about 1 l/s back) empties the arteries
