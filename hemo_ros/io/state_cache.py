"""Cache of settled (periodic) model states, so a restart on an unchanged case goes live at once.

Files live in ``$HEMO_ROS_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/hemo_ros/periodic``, else
``~/.cache/hemo_ros/periodic``: the user's cache, never the package directory, so a read-only
install works. One file per key, ``<key>.pickle``: the model's ``save_state()`` and how it
was reached. The key hashes the whole case (every value, inlet tables inlined, not the file
path), the time step, the start-up scales and the solver's and case package's sources, so a
changed case, dt, scale or solver never finds an old state. The files are pickles written by
hemo_ros for the same user; one that does not load is ignored and written again. Where the
directory cannot be written, nothing is cached and the caller settles every time.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path
import pickle
from typing import Any, Optional

from hemo_ros.case import Case
from hemo_ros.case.dump import case_to_dict

CACHE_ENV = 'HEMO_ROS_CACHE_DIR'
_PACKAGE = Path(__file__).resolve().parents[1]


def cache_dir() -> Path:
    """Directory of the cached periodic states (see the module docstring)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache'
    return Path(base) / 'hemo_ros' / 'periodic'


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of the solver and case sources: a changed solver invalidates every state."""
    from importlib import metadata
    h = hashlib.sha256()
    try:
        h.update(metadata.version('hemo_ros').encode())
    except metadata.PackageNotFoundError:   # a source tree on PYTHONPATH: the sources decide
        pass
    rooms = ('numerics', 'laws', 'blocks', 'oned', 'axisym', 'patient', 'case')
    for path in sorted(p for room in rooms for p in _PACKAGE.glob(f'{room}/**/*.py')):
        h.update(path.relative_to(_PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def state_key(case: Case, dt: float, extra: Optional[dict[str, Any]] = None) -> str:
    """Key of the periodic state of ``case`` stepped at ``dt`` [s] with settings ``extra``."""
    data = {'case': case_to_dict(case), 'dt': float(dt), 'extra': extra or {},
            'code': code_version()}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=repr).encode()).hexdigest()


def load_state(key: str) -> Optional[dict[str, Any]]:
    """``{'state': ..., 'info': {...}, 'path': str}`` cached under ``key``, or None."""
    path = cache_dir() / f'{key}.pickle'
    try:
        with open(path, 'rb') as f:
            entry = pickle.load(f)
        if not isinstance(entry, dict) or entry.get('key') != key:
            return None
    except Exception:  # noqa: BLE001 - missing, truncated or foreign file: not cached
        return None
    entry['path'] = str(path)
    return entry


def save_state(key: str, state: Any, info: dict[str, Any]) -> tuple[Optional[Path], str]:
    """Cache ``state`` under ``key``; (path, '') or (None, why it could not be written)."""
    path = cache_dir() / f'{key}.pickle'
    tmp = path.with_name(f'{path.name}.{os.getpid()}.part')
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, 'wb') as f:
            pickle.dump({'key': key, 'state': state, 'info': info}, f,
                        protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except (OSError, pickle.PicklingError, TypeError, AttributeError) as exc:
        if tmp.is_file():
            tmp.unlink()
        return None, f'{type(exc).__name__}: {exc}'
    return path, ''
