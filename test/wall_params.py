"""Physical wall parameters shared by the wall-model tests.

The values and their sources now live in :mod:`hemo_ros.laws.wall_presets` (the
comparison studies use them too); this module re-exports them under the old names.
"""
from hemo_ros.laws.wall_presets import (  # noqa: F401
    ADVENTITIA,
    MEDIA,
    OMEGA,
    P_REF,
    PERIOD,
    PHI,
    PRONY_MODULI,
    PRONY_RATES,
    R_REF,
    TAN_LOSS,
    TAU_EPS,
    TAU_SIG,
    E,
    H,
    wall,
)
