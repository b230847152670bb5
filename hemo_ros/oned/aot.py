"""Ahead-of-time compiled entry points of the 1D step, loaded without importing numba.

``python -m hemo_ros.warmup`` (run by ``make venv``) compiles the kernels that Python
calls in a run (:data:`ENTRY_POINTS`) with ``numba.pycc`` into one extension module, for the
argument types of a sample step, and writes beside it the fingerprint of what it was built
from (kernel sources, numba, Python, CPU) and the argument layout of each entry point. A
start then loads machine code in a few milliseconds instead of importing numba and loading
its cache (about 0.5 s). It is the same source compiled by the same numba for the same CPU
features, so it gives the same numbers as the JIT (``test_aot.py`` checks).

Where the module is missing, stale or built for other argument layouts, the numba JIT (with
its cache) runs instead: :func:`entry` returns None, and :class:`Checked` falls back per call.
The module lives next to this file, or, where the package is not writable, in
``$XDG_CACHE_HOME/hemo_ros`` (default ``~/.cache/hemo_ros``).
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import inspect
import json
import os
from pathlib import Path
import platform
import sys
from typing import Any, Callable, Optional

import numpy as np

from hemo_ros.laws import registry

MODULE = '_step_aot'
HERE = Path(__file__).resolve().parent
SOURCES = (HERE / 'kernels.py', HERE.parent / 'blocks' / 'kernels.py')
# entry point -> names of the parameters that change from call to call (checked at every
# call); the others (records built once) are checked again only when another object is passed
ENTRY_POINTS = {
    'newton_step': ('x_cur', 'x_prev', 'x_prev2', 'inflow', 'dt', 'p0', 'k', 'x_out', 'rs_out'),
    'evaluate': ('x', 'x_cur', 'x_prev', 'inflow', 'dt', 'p0', 'k', 'spatial', 'ws', 'r', 'dpdA',
                 'data'),
    'probe_fields': ('x',),
    'lu_symbolic': ('B_indptr', 'B_rows', 'n', 'capacity'),
    'fold_pressure': ('full', 'out', 'ratio'),
}


def fingerprint() -> str:
    """Hash of what the module must match: the kernels' source, numba and Python, CPU flags."""
    from importlib.metadata import version
    h = hashlib.sha256()
    for path in SOURCES + tuple(registry.sources()):    # with the shipped tube laws' files
        h.update(path.read_bytes())
    h.update(f'{version("numba")} {sys.version} {platform.machine()}'.encode())
    h.update(_cpu_flags().encode())
    return h.hexdigest()


def _cpu_flags() -> str:
    """The CPU's feature flags (Linux), or the processor's name elsewhere."""
    try:
        with open('/proc/cpuinfo') as f:
            return next((line for line in f if line.startswith('flags')), '')
    except OSError:
        return platform.processor()


def spec(value: Any) -> Any:
    """Argument layout as the compiled code sees it: dtype, ndim, contiguity of arrays.

    A record (``NamedTuple``) is its type name and its fields' names and layouts.
    """
    if isinstance(value, np.ndarray):
        return ('array', value.dtype.str, value.ndim, bool(value.flags.c_contiguous),
                bool(value.flags.writeable))
    if isinstance(value, tuple) and hasattr(value, '_fields'):
        return ('record', type(value).__name__,
                tuple((f, spec(v)) for f, v in zip(value._fields, value)))
    if isinstance(value, tuple):
        return tuple(spec(v) for v in value)
    if isinstance(value, (bool, np.bool_)):
        return 'bool'
    if isinstance(value, (int, np.integer)):
        return 'int'
    if isinstance(value, (float, np.floating)):
        return 'float'
    return type(value).__name__


def positions(name: str, kernel: Callable) -> tuple[int, ...]:
    """Argument positions of the parameters :data:`ENTRY_POINTS` names for entry ``name``."""
    params = list(inspect.signature(getattr(kernel, 'py_func', kernel)).parameters)
    return tuple(params.index(p) for p in ENTRY_POINTS[name])


def _as_tuples(v: Any) -> Any:
    return tuple(_as_tuples(x) for x in v) if isinstance(v, list) else v


def default_folder() -> Path:
    """Where :func:`build` writes: the package if writable, else the user cache."""
    return next(f for f in locations() if _writable(f))


def locations() -> list[Path]:
    """Directories searched for the module, first the package's own."""
    cache = Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache')) / 'hemo_ros'
    return [HERE, cache]


_LOADED: Optional[dict] = None


def entry(name: str) -> Optional[tuple[Callable, tuple]]:
    """(compiled function, argument specs) of entry point ``name``, or None (use the JIT)."""
    global _LOADED
    if _LOADED is None:
        _LOADED = _load()
    return _LOADED.get(name)


def _load() -> dict:
    """Entry points of the first up-to-date module found; empty if there is none."""
    if os.environ.get('HEMO_ROS_NO_AOT'):
        return {}
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    want = None
    for folder in locations():
        meta, lib = folder / f'{MODULE}.json', folder / f'{MODULE}{suffix}'
        if not (meta.is_file() and lib.is_file()):
            continue
        try:    # an unreadable or half-written build, or numba without metadata: the JIT runs
            info = json.loads(meta.read_text())
            want = want or fingerprint()
            if info.get('fingerprint') != want:
                continue
            spec_ = importlib.util.spec_from_file_location(MODULE, lib)
            module = importlib.util.module_from_spec(spec_)
            spec_.loader.exec_module(module)
            return {n: (getattr(module, n), _as_tuples(s)) for n, s in info['specs'].items()}
        except (OSError, ValueError, ImportError, KeyError, AttributeError):
            continue
    return {}


class Checked:
    """Entry point ``name``: the compiled module where it takes the arguments, else the JIT.

    Arguments of a layout other than the module was built for would be misread, so they are
    checked: the arrays that change from call to call every time, the others when a different
    object is passed (about 5 µs per call of ``newton_step``).
    """

    def __init__(self, name: str, jit: Callable) -> None:
        self.name, self.jit = name, jit
        self._aot = entry(name)
        self._ids: Optional[list] = None
        self._arrays: tuple = ()
        self._varying = positions(name, jit)
        if self._aot is not None:
            specs = self._aot[1]
            # scalars convert safely whatever their type; only arrays are checked
            self._arrays = tuple(i for i in self._varying if isinstance(specs[i], tuple))

    def __call__(self, *args: Any) -> Any:
        """Call the compiled module if it takes ``args``, else the JIT."""
        return self.select(args)(*args)

    def select(self, args: tuple) -> Callable:
        """The function to call with ``args``."""
        if self._aot is None:
            return self._jit()
        fn, specs = self._aot
        ids = list(map(id, args))
        for i in self._varying:
            ids[i] = 0
        if ids != self._ids:
            if spec(args) != specs:
                return self._jit()
            self._ids = ids
            return fn
        for i in self._arrays:
            if spec(args[i]) != specs[i]:
                return self._jit()
        return fn

    def _jit(self) -> Callable:
        from hemo_ros.numerics.jit import compiled
        self.jit = compiled(self.jit)
        return self.jit


def build(samples: dict[str, tuple], folder: Optional[Path] = None) -> Path:
    """Compile :data:`ENTRY_POINTS` for the argument types of ``samples`` (name -> args).

    Writes the module and its fingerprint into ``folder`` (default: the package if writable,
    else the user cache); returns the module's path.
    """
    import numba
    from numba.core import codegen
    from numba.pycc import CC

    from hemo_ros.numerics import jit
    jit.compile_all()
    folder = folder or default_folder()
    folder.mkdir(parents=True, exist_ok=True)
    cc = CC(MODULE)
    cc.output_dir = str(folder)
    cc.target_cpu = 'host'
    specs = {}
    for name, args in samples.items():
        kernel = jit.compiled(getattr(sys.modules['hemo_ros.oned.kernels'], name))
        kernel(*args)                               # compiles the overload of these types
        sig = tuple(numba.typeof(a) for a in args)
        restype = kernel.overloads[sig].signature.return_type
        cc.export(name, restype(*sig))(kernel.py_func)
        specs[name] = spec(tuple(args))
    # pycc selects ISA features by CPU name alone; use the host's own, as the JIT does, so
    # both compile the same instructions (a hypervisor may hide some the name implies)
    features = codegen.AOTCPUCodegen._customize_tm_features
    codegen.AOTCPUCodegen._customize_tm_features = codegen.CPUCodegen._get_host_cpu_features
    try:
        cc.compile()
    finally:
        codegen.AOTCPUCodegen._customize_tm_features = features
    meta = {'fingerprint': fingerprint(), 'specs': specs}
    (folder / f'{MODULE}.json').write_text(json.dumps(meta))
    global _LOADED
    _LOADED = None
    return folder / f'{MODULE}{importlib.machinery.EXTENSION_SUFFIXES[0]}'


def _writable(folder: Path) -> bool:
    return os.access(folder if folder.exists() else folder.parent, os.W_OK)
