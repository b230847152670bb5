"""Physical viscoelastic wall parameters, and their calibration to an elastic wall.

Common carotid artery of the Boileau et al. (2015, Int. J. Numer. Meth. Biomed. Eng.
31:e02732) benchmark 2 / Xiao, Alastruey & Figueroa (2014, Int. J. Numer. Meth. Biomed. Eng.
30:204-231): lumen radius 3 mm, wall thickness 0.3 mm, E = 700 kPa at a diastolic reference
pressure of 10.9 kPa, period 1.1 s.

Viscous parameters are calibrated, not fitted here: Avolio (1980, Med. Biol. Eng. Comput.
18:709-718) modelled arterial wall viscosity by a loss angle of about 15 degrees at cardiac
frequencies. Kelvin-Voigt: phi = E tan(15 deg) / omega at omega = 2 pi / T. SLS: the ratio
tau_sigma / tau_epsilon whose maximum loss tangent is tan(15 deg), peaking at omega.
Prony: three branches with relaxation times spread over three decades (the discrete
relaxation spectrum of Holzapfel, Gasser & Stadler 2002, Eur. J. Mech. A/Solids 21:441-463),
moduli of the order of E. Two layers: media : adventitia thickness about 2 : 1 (Holzapfel,
Gasser & Ogden 2000, J. Elasticity 61:1-48, rabbit carotid: 0.26 and 0.13 mm), the
adventitia softer at physiological strain.

The carotid constants (``E``, ``PHI``, ``TAU_SIG``, ... and :func:`wall`) are the values the
wall-model tests use. :func:`viscoelastic_variant` applies the same recipe to any
single-layer linear elastic wall and period, and (``match_storage=True``) scales the moduli so
that the storage stiffness at the heart rate equals the elastic wall's: the E of an elastic
1D model is a dynamic modulus fitted to pulsatile data (Xiao et al. 2014 fit it to the wave
speed), so a viscoelastic model of the same artery keeps that stiffness at the heart rate and
adds only the dissipation. :func:`dynamic_stiffness` measures storage and loss stiffness of
any tube law by driving it harmonically.
"""
from __future__ import annotations

from dataclasses import replace
import math

import numpy as np

from hemo_ros.case import Wall, WallLayer
from hemo_ros.laws.wall import WALL_MODELS

R_REF = 3.0e-3            # [m]
H = 3.0e-4                # [m]
E = 7.0e5                 # [Pa]
P_REF = 1.09e4            # [Pa]
PERIOD = 1.1              # [s]
OMEGA = 2.0 * math.pi / PERIOD
LOSS_ANGLE_DEG = 15.0     # Avolio (1980)
TAN_LOSS = math.tan(math.radians(LOSS_ANGLE_DEG))


def sls_times(tan_loss: float, omega: float) -> tuple[float, float]:
    """SLS (tau_sigma, tau_epsilon) [s] whose loss tangent peaks at ``omega`` with ``tan_loss``.

    The SLS loss tangent omega (tau_s - tau_e) / (1 + omega^2 tau_s tau_e) peaks at
    omega = 1/sqrt(tau_s tau_e) with value (r - 1)/(2 sqrt(r)), r = tau_s/tau_e (Fung 1993,
    Biomechanics, sec. 2.11); solving for sqrt(r) gives the root below.
    """
    root = 0.5 * (2.0 * tan_loss + math.sqrt(4.0 * tan_loss ** 2 + 4.0))   # sqrt(r)
    tau_eps = 1.0 / (omega * root)
    return tau_eps * root ** 2, tau_eps


PHI = E * TAN_LOSS / OMEGA                                   # ~3.3e4 Pa s
TAU_SIG, TAU_EPS = sls_times(TAN_LOSS, OMEGA)                # ~0.23 s, ~0.13 s
PRONY_MODULI = (0.25 * E, 0.15 * E, 0.10 * E)
PRONY_RATES = (1.0, 10.0, 100.0)

# Media and adventitia of the carotid (thickness 2 : 1, moduli 8 : 5, see the module docstring).
MEDIA = WallLayer(thickness=2.0e-4, E=8.0e5, poisson=0.5, tau_sigma=TAU_SIG, tau_epsilon=TAU_EPS)
ADVENTITIA = WallLayer(thickness=1.0e-4, E=5.0e5, poisson=0.5,
                       prony_moduli=(0.2e5, 0.5e5), prony_rates=(2.0, 40.0))
# The same layers as fractions of the single-layer wall (for other arteries).
MEDIA_THICKNESS_FRACTION = MEDIA.thickness / H
MEDIA_MODULUS_RATIO = MEDIA.E / E
ADVENTITIA_MODULUS_RATIO = ADVENTITIA.E / E
ADVENTITIA_PRONY_RATIOS = tuple(m / E for m in ADVENTITIA.prony_moduli)


def wall(kind: str, **kw) -> Wall:
    """A carotid wall of ``kind`` with the parameters above (overridable)."""
    base = dict(kind=kind, E=E, thickness=H, poisson=0.5, reference_pressure=P_REF)
    extra = {'kelvin_voigt': dict(wall_viscosity=PHI),
             'sls': dict(tau_sigma=TAU_SIG, tau_epsilon=TAU_EPS),
             'prony': dict(prony_moduli=PRONY_MODULI, prony_rates=PRONY_RATES),
             'two_layer': dict(layers=(MEDIA, ADVENTITIA)),
             'gent': dict(shear_modulus=E / 3.0, jm=1.0)}.get(kind, {})
    return Wall(**{**base, **extra, **kw})


def dynamic_stiffness(wall_spec: Wall, R_ref: float, omega: float, strain: float = 1.0e-3,
                      steps_per_cycle: int = 1000, cycles: int = 8) -> tuple[float, float]:
    """Storage and loss stiffness of a tube law at angular frequency ``omega``.

    The law is driven with the lumen strain eps(t) = ``strain`` sin(omega t) from rest and
    stepped with its own recursion; over the last cycle p - p_ref is projected on sin and cos:
    p ~ k' eps + k'' eps_dot / omega. For the thin elastic law k' = E h / (R (1 - nu^2)),
    k'' = 0; the loss tangent is k''/k'.

    Parameters
    ----------
    wall_spec : Wall
        Case-file wall (any kind in ``WALL_MODELS``).
    R_ref : float
        Reference lumen radius [m].
    omega : float
        Angular frequency [rad/s].
    strain, steps_per_cycle, cycles : optional
        Amplitude [-] (small: linear response), time steps per cycle, cycles driven (the
        transient from rest decays as exp(-t/tau) for the slowest relaxation time tau).

    Returns
    -------
    (float, float)
        k' and k'' [Pa].
    """
    law = WALL_MODELS[wall_spec.kind].from_specs([wall_spec], np.array([R_ref]))
    dt = 2.0 * math.pi / omega / steps_per_cycle
    phase = omega * dt * np.arange(1, cycles * steps_per_cycle + 1)
    area = law.A_ref * (1.0 + strain * np.sin(phase)) ** 2
    state = law.init_state(law.A_ref.copy())
    p = np.empty(phase.size)
    for k in range(phase.size):
        a = area[k:k + 1]
        p[k] = law.pressure(a, state, dt)[0][0]
        state = law.update_state(a, state, dt)
    last = slice(-steps_per_cycle, None)
    dp = p[last] - law.p_ref[0]
    storage = 2.0 * np.mean(dp * np.sin(phase[last])) / strain
    loss = 2.0 * np.mean(dp * np.cos(phase[last])) / strain
    return float(storage), float(loss)


def elastic_stiffness(elastic: Wall, R_ref: float) -> float:
    """Thin-wall stiffness E h / (R_ref (1 - nu^2)) [Pa] of a linear elastic wall."""
    return elastic.E * elastic.thickness / (R_ref * (1.0 - elastic.poisson ** 2))


def _scaled(w: Wall, factor: float) -> Wall:
    """``w`` with every modulus (walls and layers) multiplied by ``factor``."""
    layers = tuple(replace(la, E=la.E * factor,
                           prony_moduli=tuple(m * factor for m in la.prony_moduli))
                   for la in w.layers)
    return replace(w, E=w.E * factor, prony_moduli=tuple(m * factor for m in w.prony_moduli),
                   layers=layers)


def _recipe(kind: str, elastic: Wall, omega: float, tan_loss: float) -> Wall:
    """The uncalibrated viscoelastic wall of ``kind`` built from ``elastic`` (see module doc)."""
    base = dict(E=elastic.E, thickness=elastic.thickness, poisson=elastic.poisson,
                reference_pressure=elastic.reference_pressure)
    if kind == 'kelvin_voigt':
        return Wall(kind=kind, wall_viscosity=elastic.E * tan_loss / omega, **base)
    tau_s, tau_e = sls_times(tan_loss, omega)
    if kind == 'sls':
        return Wall(kind=kind, tau_sigma=tau_s, tau_epsilon=tau_e, **base)
    if kind == 'two_layer':
        h_media = MEDIA_THICKNESS_FRACTION * elastic.thickness
        media = WallLayer(h_media, MEDIA_MODULUS_RATIO * elastic.E, elastic.poisson,
                          tau_sigma=tau_s, tau_epsilon=tau_e)
        adventitia = WallLayer(elastic.thickness - h_media, ADVENTITIA_MODULUS_RATIO * elastic.E,
                               elastic.poisson,
                               prony_moduli=tuple(r * elastic.E for r in ADVENTITIA_PRONY_RATIOS),
                               prony_rates=ADVENTITIA.prony_rates)
        return Wall(kind=kind, layers=(media, adventitia), **base)
    raise ValueError(f"viscoelastic variant kind {kind!r} is not supported: use "
                     "'kelvin_voigt', 'sls' or 'two_layer'")


def viscoelastic_variant(kind: str, elastic: Wall, R_ref: float, period: float,
                         tan_loss: float = TAN_LOSS, match_storage: bool = True) -> Wall:
    """A viscoelastic wall of ``kind`` for the artery whose elastic wall is ``elastic``.

    Parameters
    ----------
    kind : {'kelvin_voigt', 'sls', 'two_layer'}
        Wall model. Kelvin-Voigt: phi = E tan_loss / omega. SLS: relaxation times of
        :func:`sls_times`. Two layers: media (2/3 of h, modulus 8/7 E, that SLS) and
        adventitia (1/3 of h, 5/7 E, Prony branches 2/70 E, 5/70 E at 2 and 40 1/s), the
        carotid layers of the module docstring as fractions of the single layer.
    elastic : Wall
        A 'linear_elastic' wall (E [Pa], thickness [m], poisson, reference_pressure [Pa]).
    R_ref : float
        Reference lumen radius [m] (the mean radius of a tapered vessel is adequate).
    period : float
        Cardiac period T [s]; omega = 2 pi / T.
    tan_loss : float
        Loss tangent at omega (default tan 15 deg, Avolio 1980).
    match_storage : bool
        Scale all moduli (relaxation times kept) so that the storage stiffness at omega,
        measured by :func:`dynamic_stiffness`, equals ``elastic``'s thin-wall stiffness.
        The response is linear in the moduli, so one scaling is exact.

    Returns
    -------
    Wall
    """
    if elastic.kind != 'linear_elastic':
        raise ValueError(f"wall study: the case's wall type is {elastic.kind!r}; the "
                         "viscoelastic variants are built from a 'linear_elastic' wall "
                         '(E, thickness). Fix: give the case linear_elastic walls')
    if not (period > 0.0 and R_ref > 0.0):
        raise ValueError(f'`period` ({period!r} s) and `R_ref` ({R_ref!r} m) must be positive')
    omega = 2.0 * math.pi / period
    w = _recipe(kind, elastic, omega, tan_loss)
    if not match_storage or kind == 'kelvin_voigt':
        # Kelvin-Voigt: storage modulus E at every frequency already (E* = E + i omega phi)
        return w
    storage, _ = dynamic_stiffness(w, R_ref, omega)
    return _scaled(w, elastic_stiffness(elastic, R_ref) / storage)
