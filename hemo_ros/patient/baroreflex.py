"""Carotid-sinus baroreflex, simplified from Ursino 1998 (Am. J. Physiol. 275:H1733).

Input: the beat-mean pressure at a probe. Kept from Ursino's model: the sigmoidal afferent
firing f_a(P) (his eq. 2, static part), the sympathetic and vagal efferent firing f_es(f_a),
f_ev(f_a) (eqs. 3-4), and first-order effectors with his gains and time constants for the
heart period (sympathetic and vagal parts) and the peripheral (splanchnic) resistance
(eqs. 5-7, 13-16), and, for a case with a heart, the ventricular contractilities E_max,lv and
E_max,rv and the unstressed volume of the systemic veins (his splanchnic and extrasplanchnic
veins together), each effector acting on the efferent firing of its own pure delay ago. Left
out: the afferent's rate-sensitive dynamics. Ursino's pressure scale is kept by shifting the
probe pressure so that the set point maps to his P_n = 92 mmHg; the outputs are factors (and
a volume shift) relative to the set point (1 and 0 there), with optional extra gains.

Parameter values are Ursino 1998's, Table 1 (afferent, efferent) and Table 2 (effectors:
gains, time constants, delays, values at rest).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hemo_ros.units import MMHG

# afferent (Ursino 1998 Table 1): spikes/s, mmHg
F_MIN, F_MAX, K_A, P_N = 2.52, 47.78, 11.758, 92.0
# sympathetic efferent: spikes/s, s; vagal efferent: spikes/s
F_ES0, F_ES_INF, K_ES, F_ES_MIN = 16.11, 2.10, 0.0675, 2.66
F_EV0, F_EV_INF, F_AB0, K_EV = 3.2, 6.3, 25.0, 7.06
# effectors (Table 2): gain, time constant [s]; heart period T0 [s], resistance R0 [mmHg s/ml]
G_T_SYMP, TAU_T_SYMP = -0.13, 2.0
G_T_VAGAL, TAU_T_VAGAL = 0.09, 1.5
G_R, TAU_R, R0 = 0.695, 6.0, 2.49
T0 = 0.58
# ventricular contractility [mmHg/ml], venous unstressed volume [ml] (splanchnic +
# extrasplanchnic veins: -265.4 - 132.5 ml, both tau 20 s, 1435.4 + 1537 ml at rest)
G_E_LV, G_E_RV, TAU_E, E_LV0, E_RV0 = 0.475, 0.282, 8.0, 2.392, 1.412
G_V, TAU_V, V_U0 = -397.9, 20.0, 2972.4
# pure delays [s] of (T sympathetic, T vagal, R, E_lv, E_rv, V_u)
DELAYS = np.array([2.0, 0.2, 2.0, 2.0, 2.0, 5.0])


def afferent(p_mmhg: float) -> float:
    """Afferent firing [spikes/s] at carotid-sinus pressure ``p_mmhg`` (static sigmoid)."""
    e = np.exp((p_mmhg - P_N) / K_A)
    return float((F_MIN + F_MAX * e) / (1.0 + e))


def efferent(f_a: float) -> tuple[float, float]:
    """Sympathetic and vagal efferent firing [spikes/s] at afferent firing ``f_a``."""
    f_es = F_ES_INF + (F_ES0 - F_ES_INF) * np.exp(-K_ES * f_a)
    e = np.exp((f_a - F_AB0) / K_EV)
    f_ev = (F_EV0 + F_EV_INF * e) / (1.0 + e)
    return float(f_es), float(f_ev)


def effector_inputs(f_es: float, f_ev: float) -> np.ndarray:
    """Steady-state effector deviations at efferent firing ``f_es``, ``f_ev`` [spikes/s].

    (dT_symp [s], dT_vagal [s], dR [mmHg s/ml], dE_lv, dE_rv [mmHg/ml], dV_u [ml]).
    """
    symp = np.log(f_es - F_ES_MIN + 1.0) if f_es >= F_ES_MIN else 0.0
    return np.array([G_T_SYMP * symp, G_T_VAGAL * f_ev, G_R * symp, G_E_LV * symp,
                     G_E_RV * symp, G_V * symp])


def effector_targets(p_mmhg: float) -> np.ndarray:
    """Steady-state effector deviations (:func:`effector_inputs`) at pressure ``p_mmhg``."""
    return effector_inputs(*efferent(afferent(p_mmhg)))


TAUS = np.array([TAU_T_SYMP, TAU_T_VAGAL, TAU_R, TAU_E, TAU_E, TAU_V])


@dataclass
class Baroreflex:
    """State of the reflex: effector deviations x (3,), set point [Pa], extra gains."""

    set_point: float
    heart_period_gain: float = 1.0
    resistance_gain: float = 1.0
    t: float = 0.0                                   # reflex time [s]
    history: list = field(default_factory=list)      # (time [s], f_es, f_ev) per update

    def __post_init__(self) -> None:
        self.x = effector_targets(P_N)
        self._x0 = self.x.copy()
        self._rest = efferent(afferent(P_N))

    def update(self, mean_pressure: float, dt: float) -> None:
        """Advance the effectors by ``dt`` [s] at beat-mean pressure ``mean_pressure`` [Pa].

        Each effector follows the efferent firing of its delay ago (:data:`DELAYS`; the
        firing at rest before the reflex engaged), as a first-order lag: exact for firing
        held over ``dt``.
        """
        p_u = P_N + (mean_pressure - self.set_point) / MMHG
        self.t += dt
        self.history.append((self.t, *efferent(afferent(p_u))))
        while len(self.history) > 1 and self.history[1][0] <= self.t - DELAYS.max():
            self.history.pop(0)
        target = np.array([effector_inputs(*self._firing(self.t - d))[i]
                           for i, d in enumerate(DELAYS)])
        self.x = target + (self.x - target) * np.exp(-dt / TAUS)

    def _firing(self, t: float) -> tuple[float, float]:
        """Efferent firing (f_es, f_ev) in force at reflex time ``t`` [s]."""
        last = self._rest
        for t_k, f_es, f_ev in self.history:
            if t_k > t + 1e-12:
                break
            last = (f_es, f_ev)
        return last

    @property
    def heart_period_factor(self) -> float:
        """Heart period relative to the set point [-]."""
        t, t_ref = T0 + self.x[0] + self.x[1], T0 + self._x0[0] + self._x0[1]
        return float(max(1.0 + self.heart_period_gain * (t / t_ref - 1.0), 0.25))

    @property
    def resistance_factor(self) -> float:
        """Peripheral resistance relative to the set point [-]."""
        r, r_ref = R0 + self.x[2], R0 + self._x0[2]
        return float(max(1.0 + self.resistance_gain * (r / r_ref - 1.0), 0.1))

    def contractility_factor(self, side: str) -> float:
        """Ventricular E_max of ``side`` ('left', 'right') relative to the set point [-]."""
        k, e0 = (3, E_LV0) if side == 'left' else (4, E_RV0)
        return float((e0 + self.x[k]) / (e0 + self._x0[k]))

    @property
    def venous_volume_shift(self) -> float:
        """Change of the systemic veins' unstressed volume from the set point [m^3]."""
        return float(self.x[5] - self._x0[5]) * 1.0e-6
