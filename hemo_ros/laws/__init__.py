"""Constitutive laws: tube laws of the wall, blood (viscosity) laws, velocity profiles.

Each model is a small class that takes and returns arrays; a case file's ``type:`` key selects
the class through a plain dict in the model's module. Models never log or read files.
Importing this package completes the tube-law registry (:mod:`.registry`, ``WALL_MODELS``):
``wall.py`` and the viscoelastic, layered and hyperelastic modules register their laws there
when imported; a shipped law's module must be imported here.
"""
from hemo_ros.laws import hyperelastic, layered, viscoelastic  # noqa: F401
