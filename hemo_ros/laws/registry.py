"""Registry of tube laws as compiled blocks, and the compiled dispatch generated from it.

A tube law is one file that provides, and registers with one call of
:func:`register_tube_law`:

* a class derived from :class:`~hemo_ros.laws.wall.TubeLaw`: the Python side, which
  builds the law's nodal parameters from the case walls (``from_specs``) and gives the
  parameters of one step (``step_terms`` -> (p0, k)), the elastic ones (``elastic_terms`` ->
  (k, c)), the elastic pressure and the inverse law ``area`` for initial conditions;
* a compiled function, decorated with :func:`hemo_ros.numerics.jit.njit`,
  ``law(A, A_ref, p0, k, c) -> (p, dp_dA, inside)``: the pressure [Pa] of one node at lumen
  area ``A`` [m^2] over one step, its derivative dp/dA [Pa/m^2], and False where ``A`` is
  outside the law's domain; ``A_ref`` [m^2] is the node's reference area, ``p0`` [Pa] and
  ``k`` [Pa] the step's terms, ``c`` the law's own constant (an exponent, a limiting
  extensibility; 0 if it has none). The compiled step calls it with ``p0 = 0`` and the elastic
  terms for the characteristic wave speeds.

Registration gives the class its ``form``, the code the compiled step dispatches on: the
kernels call :func:`tube_law` through a chain of ``if form == code`` generated from the
registry (:func:`tube_law_dispatch`). Laws defined in the ``hemo_ros`` package are *shipped*:
they are in the dispatch of :mod:`hemo_ros.oned.kernels`, and so in its ahead-of-time build
(their files are in the build's fingerprint, :func:`sources`). A shipped law's module must be
imported by ``hemo_ros/laws/__init__.py``. A law registered at run time (a test's,
a user's) is not: a network that uses one runs a JIT copy of the step whose dispatch has every
registered law (:func:`hemo_ros.oned.walls.step_kernels`).
"""
from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hemo_ros.numerics import jit
from hemo_ros.numerics.jit import FAST, njit

WALL_MODELS: dict[str, type] = {}     # case file wall.type -> tube-law class
TUBE_LAWS: list[Callable] = []        # form code -> compiled law
PACKAGE = 'hemo_ros.'


def register_tube_law(name: str, cls: type, law: Callable) -> None:
    """Register tube-law class ``cls`` as wall type ``name`` with compiled law ``law``.

    Classes that share a compiled law (the linear elastic and viscoelastic laws) share its
    form code.
    """
    if name in WALL_MODELS and WALL_MODELS[name] is not cls:
        raise ValueError(f'wall type {name!r} is registered already')
    if law not in TUBE_LAWS:
        TUBE_LAWS.append(law)
        if shipped(len(TUBE_LAWS) - 1):
            jit.STAMP_FILES.add(Path(inspect.getsourcefile(law.py_func)))
    cls.form = TUBE_LAWS.index(law)
    WALL_MODELS[name] = cls


def shipped(form: int) -> bool:
    """Whether the law of ``form`` is defined in the package (in the ahead-of-time build)."""
    return TUBE_LAWS[form].py_func.__module__.startswith(PACKAGE)


def shipped_forms() -> list[int]:
    """Form codes of the shipped laws."""
    return [f for f in range(len(TUBE_LAWS)) if shipped(f)]


def sources() -> list[Path]:
    """Source files of the shipped compiled laws."""
    return sorted({Path(inspect.getsourcefile(TUBE_LAWS[f].py_func)) for f in shipped_forms()})


def tube_law_dispatch(forms: list[int]) -> Any:
    """Compiled ``tube_law(A, form, A_ref, p0, k, c) -> (p, dp_dA, inside)`` over ``forms``.

    A chain of ``if form == code: return law(A, A_ref, p0, k, c)``; a form not in ``forms``
    gives (nan, nan, False), so a step that meets one fails as out of domain.
    """
    lines = ['def tube_law(A, form, A_ref, p0, k, c):']
    for f in forms:
        lines += [f'    if form == {f}:', f'        return law{f}(A, A_ref, p0, k, c)']
    lines.append('    return np.nan, np.nan, False')
    namespace = {'np': np, **{f'law{f}': TUBE_LAWS[f] for f in forms}}
    exec(compile('\n'.join(lines), f'<tube_law dispatch {forms}>', 'exec'), namespace)
    return njit(error_model='numpy', fastmath=FAST)(namespace['tube_law'])
