"""Two-Hill activation of a heart chamber and its timing at another heart rate."""
from __future__ import annotations

import numpy as np

from hemo_ros.case import Activation

NORMALISE_STEP = 1.0e-5     # [s] grid of the peak search, as svZeroDSolver's normalisation


class TwoHill:
    """a(t) in [0, 1]: the two-Hill activation, peak normalised to 1 over one beat.

    The form of Regazzoni et al. 2022 (Comput. Methods Appl. Mech. Eng. 373:113268) and of
    svZeroDSolver's ``two_hill``.

    At a heart period T other than the case's T0, the onset and both time constants scale by
    sqrt(T / T0): electromechanical systole lengthens with the square root of the RR interval
    (Bazett 1920, Heart 7:353), so diastole takes most of a change of rate.
    """

    def __init__(self, act: Activation, period: float) -> None:
        self.act, self.base_period = act, float(period)
        self.set_period(period)

    def set_period(self, period: float) -> None:
        """Adopt heart period ``period`` [s] (timing rescaled, peak normalised again)."""
        self.period = float(period)
        f = np.sqrt(self.period / self.base_period)
        self.t_shift, self.tau1, self.tau2 = (f * v for v in
                                              (self.act.t_shift, self.act.tau1, self.act.tau2))
        grid = np.arange(0.0, self.period, NORMALISE_STEP)
        self.norm = 1.0 / float(np.max(self._shape(grid)))

    def _shape(self, tc: np.ndarray | float) -> np.ndarray | float:
        g1 = (tc / self.tau1) ** self.act.m1
        g2 = (tc / self.tau2) ** self.act.m2
        return g1 / (1.0 + g1) / (1.0 + g2)

    def __call__(self, phase_time: float) -> float:
        """Activation at time ``phase_time`` [s] since the start of the beat."""
        tc = (phase_time - self.t_shift) % self.period
        return self.norm * float(self._shape(tc))
