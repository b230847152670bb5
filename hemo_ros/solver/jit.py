"""numba compilation deferred to first use, so that importing the solver does not import numba.

The kernels of :mod:`hemo_ros.solver.kernels` and :mod:`hemo_ros.solver.axisym.kernels` are
decorated with :func:`njit`. Importing numba and loading its cached machine code costs about
0.5 s of every start, which a run served by the ahead-of-time module (:mod:`.aot`) never pays.
The first call of a deferred kernel (or :func:`compile_all`) imports numba and puts every
registered kernel's dispatcher in place of its function, in its own module and wherever it was
imported by name, so that compiled callers see compiled callees.
"""
from __future__ import annotations

import functools
from typing import Any, Callable

_PENDING: list[tuple[Callable, dict]] = []
_MODULES: dict[int, dict] = {}
_READY = False


class Deferred:
    """A kernel not compiled yet: calling it compiles every kernel, then forwards the call."""

    def __init__(self, func: Callable) -> None:
        self.py_func = func
        functools.update_wrapper(self, func)

    def __call__(self, *args: Any) -> Any:
        """Compile (or load) every kernel, then call this one."""
        return compiled(self)(*args)


def njit(**options: Any) -> Callable[[Callable], Any]:
    """``numba.njit(**options)``, applied at the first call of any deferred kernel."""
    def register(func: Callable) -> Any:
        _MODULES[id(func.__globals__)] = func.__globals__
        if _READY:
            from numba import njit as numba_njit
            return numba_njit(**options)(func)
        _PENDING.append((func, options))
        return Deferred(func)
    return register


def compiled(kernel: Any) -> Any:
    """The numba dispatcher of ``kernel`` (a :class:`Deferred` or a dispatcher already)."""
    compile_all()
    if isinstance(kernel, Deferred):
        func = kernel.py_func
        return func.__globals__[func.__name__]
    return kernel


def compile_all() -> None:
    """Import numba and replace every deferred kernel by its dispatcher (compiled on demand)."""
    global _READY
    if _READY:
        return
    from numba import njit as numba_njit
    for func, options in _PENDING:
        func.__globals__[func.__name__] = numba_njit(**options)(func)
    _PENDING.clear()
    _READY = True
    for namespace in _MODULES.values():
        for name, value in list(namespace.items()):
            if isinstance(value, Deferred):
                namespace[name] = compiled(value)
