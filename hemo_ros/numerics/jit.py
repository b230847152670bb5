"""numba compilation deferred to first use, so that importing the solver does not import numba.

The kernels of :mod:`hemo_ros.oned.kernels` and :mod:`hemo_ros.axisym.kernels` are
decorated with :func:`njit`. Importing numba and loading its cached machine code costs about
0.5 s of every start, which a run served by the ahead-of-time module (:mod:`.aot`) never pays.
The first call of a deferred kernel (or :func:`compile_all`) imports numba and puts every
registered kernel's dispatcher in place of its function, in its own module and wherever it was
imported by name, so that compiled callers see compiled callees.

numba's cache keys a kernel's machine code by its own source file alone, while a kernel
inlines the tube laws it calls from other files: the cache entries of every kernel are also
keyed by the files in :data:`STAMP_FILES` (the shipped laws' files, added by
:mod:`hemo_ros.laws.registry`), so that editing a law recompiles its callers.

:func:`variant` compiles a module's kernels once more, without the cache, with some of their
globals replaced: the compiled step with a tube law registered at run time
(:mod:`hemo_ros.laws.registry`).
"""
from __future__ import annotations

import functools
import hashlib
from pathlib import Path
import types
from typing import Any, Callable

# LLVM fast-math flags of the hot loops: fused multiply-adds, reciprocals and reordered sums
# (round-off only); not 'nnan'/'ninf', so a NaN or inf still reaches the finiteness checks.
FAST = {'contract', 'arcp', 'reassoc'}

_PENDING: list[tuple[Callable, dict]] = []
_MODULES: dict[int, dict] = {}
_OPTIONS: dict[Callable, dict] = {}      # python function -> its njit options
STAMP_FILES: set[Path] = set()           # source files every cached kernel depends on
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
        _OPTIONS[func] = options
        if _READY:
            from numba import njit as numba_njit
            _resolve(func.__globals__)
            return _stamped(numba_njit(**options)(func))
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
        func.__globals__[func.__name__] = _stamped(numba_njit(**options)(func))
    _PENDING.clear()
    _READY = True
    for namespace in _MODULES.values():
        _resolve(namespace)


def _stamped(dispatcher: Any) -> Any:
    """``dispatcher`` with its cache entries keyed by :data:`STAMP_FILES` too."""
    cache = getattr(dispatcher, '_cache', None)
    cache_file = getattr(cache, '_cache_file', None)
    if cache_file is not None:          # cached (numba's NullCache has no file)
        h = hashlib.sha256(cache_file._source_stamp)
        for path in sorted(STAMP_FILES):
            h.update(path.read_bytes())
        cache_file._source_stamp = h.digest()
    return dispatcher


def _resolve(namespace: dict) -> None:
    """Put the dispatcher of every deferred kernel named in ``namespace`` in its place."""
    for name, value in list(namespace.items()):
        if isinstance(value, Deferred):
            namespace[name] = compiled(value)


def variant(namespace: dict, overrides: dict) -> types.SimpleNamespace:
    """The kernels of a module's ``namespace`` compiled afresh, with ``overrides`` as globals.

    Every kernel defined in the module (not those it imports) is copied with the new globals
    and compiled on first call without numba's cache, whose entries are keyed by the source
    file alone and so would mix the two versions. The copies call one another.
    """
    from numba import njit as numba_njit
    compile_all()
    glob = {**namespace, **overrides}
    _resolve(glob)
    for name, value in namespace.items():
        func = getattr(value, 'py_func', None)
        if func is None or func.__globals__ is not namespace or name in overrides:
            continue
        copy = types.FunctionType(func.__code__, glob, func.__name__, func.__defaults__,
                                  func.__closure__)
        options = {k: v for k, v in _OPTIONS[func].items() if k != 'cache'}
        glob[name] = numba_njit(**options)(copy)
    return types.SimpleNamespace(**glob)
