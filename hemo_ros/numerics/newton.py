"""What a Newton step of any model reports: its outcome, or the divergence that stopped it."""
from __future__ import annotations

from dataclasses import dataclass


class SolverDivergence(RuntimeError):
    """A step failed; the simulation stays at the last good state."""

    def __init__(self, detail: str, time: float, vessel: str, position: float,
                 quantity: str) -> None:
        super().__init__(f't = {time:.6f} s, vessel {vessel!r} at z = {position:.4g} m, '
                         f'{quantity}: {detail}')
        self.time, self.vessel, self.position = time, vessel, position
        self.quantity, self.detail = quantity, detail


@dataclass(frozen=True)
class StepInfo:
    """Outcome of one converged step."""

    newton_iterations: int
    residual: float
    new_beat: bool
