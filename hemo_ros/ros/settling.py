"""Settled from the first sample: run the model to its periodic state before going live.

A model started from rest needs several beats before its pressures repeat (the default case's
first beat peaks at 147 mmHg, the settled one at 129 mmHg). :class:`Settler` runs it beat after
beat, as fast as it computes, until the cycle-to-cycle change is below the case's
``solver.periodic_tol`` (:func:`~hemo_ros.patient.runner.run_periodic`, the model's own dt),
then calls ``on_live`` with the model at the start of a beat. It runs in its own thread so
the node is discoverable and reports progress on ``/diagnostics`` meanwhile. A settled state
is cached (:mod:`hemo_ros.io.state_cache`, keyed by the case, dt and start-up scales): the
next start of the same case restores it and goes live at once. Nothing here imports rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass
import threading
import time
from typing import Any, Callable, Optional

from hemo_ros.io import state_cache
from hemo_ros.patient.runner import run_periodic


class _Stopped(Exception):
    """Raised from the progress hook to end settling early (node shutting down)."""


@dataclass
class SettleReport:
    """How the patient became live: beats run, their cost, the last change, when."""

    enabled: bool
    beats: int = 0
    compute_s: float = 0.0             # wall time spent settling [s]
    change: tuple[float, float] = (float('inf'), float('inf'))   # last (p, q) change [-]
    periodic: bool = False
    live: bool = False
    live_since_sim_time: float = 0.0   # model time at which publishing started [s]
    live_since_wall: str = ''          # ISO 8601 UTC wall time of that moment
    error: str = ''
    source: str = 'off'                # 'off', 'computed' or 'cache'
    cache: str = ''                    # the cache file read or written, or why none


class Settler:
    """Settle ``model`` in a thread (if ``enabled``), then call ``on_live(report)`` there.

    ``log(level, text)`` receives the progress and the live message; ``divergence_error``
    is the exception class of a diverged step: settling then stops and the model goes live
    from rest, saying so. ``cache_key`` (:func:`~hemo_ros.io.state_cache.state_key`)
    enables the state cache; None settles every time.
    """

    def __init__(self, model: Any, enabled: bool, on_live: Callable[[SettleReport], None],
                 log: Callable[[str, str], None], divergence_error: type = RuntimeError,
                 cache_key: Optional[str] = None) -> None:
        self.model = model
        self.cache_key = cache_key
        self.report = SettleReport(enabled=enabled)
        self._on_live = on_live
        self._log = log
        self._divergence_error = divergence_error
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.failed = ''             # why the settling thread ended by an exception

    def start(self) -> None:
        """Begin settling (or go live at once when disabled)."""
        self._thread = threading.Thread(target=self._run, name='hemo_settle', daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop settling at the end of the current beat and wait for the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def _progress(self, k: int, n: int, err: tuple[float, float]) -> None:
        self.report.beats, self.report.change = k, err
        if self._stop.is_set():
            raise _Stopped

    def _run(self) -> None:
        try:
            self._settle()
        except Exception as exc:  # noqa: BLE001 - supervised: the node reports it and exits
            self.failed = f'settling failed: {type(exc).__name__}: {exc}'
            self._log('error', self.failed)

    def _settle(self) -> None:
        rep, t0 = self.report, time.monotonic()
        if rep.enabled and not self._from_cache():
            rest = self.model.save_state()
            try:
                result = run_periodic(self.model, progress=self._progress, align=False)
                rep.periodic, rep.source = result.converged, 'computed'
            except _Stopped:
                return
            except self._divergence_error as exc:
                self.model.restore_state(rest)
                rep.error = f'settling diverged ({exc}); live from rest'
                self._log('error', rep.error)
            self._to_cache()
        rep.compute_s = time.monotonic() - t0
        rep.live, rep.live_since_sim_time = True, float(self.model.t)
        rep.live_since_wall = time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())
        self._log('info', self.live_message())
        self._on_live(rep)

    def _from_cache(self) -> bool:
        """Restore the cached periodic state of this key; True if there was one."""
        entry = state_cache.load_state(self.cache_key) if self.cache_key else None
        if entry is None:
            return False
        self.model.restore_state(entry['state'])
        rep, info = self.report, entry['info']
        rep.beats, rep.change, rep.periodic = info['beats'], tuple(info['change']), True
        rep.source, rep.cache = 'cache', entry['path']
        return True

    def _to_cache(self) -> None:
        """Cache the state just settled (periodic ones only)."""
        rep = self.report
        if not (self.cache_key and rep.periodic):
            return
        path, why = state_cache.save_state(self.cache_key, self.model.save_state(),
                                           {'beats': rep.beats, 'change': list(rep.change)})
        rep.cache = str(path) if path else f'not cached ({why})'

    def live_message(self) -> str:
        """One line for the log: when the patient became live and how it settled."""
        rep = self.report
        if not rep.enabled:
            return f'patient live at {rep.live_since_wall} from rest (settle:=false)'
        state = 'periodic' if rep.periodic else 'NOT periodic within solver.periodic_tol'
        how = (f'from the cached periodic state {rep.cache} ({rep.beats} settling beats '
               f'when computed)' if rep.source == 'cache' else
               f'after {rep.beats} settling beats in {rep.compute_s:.2f} s')
        cached = f'; state cache: {rep.cache}' if rep.source == 'computed' and rep.cache else ''
        return (f'patient live at {rep.live_since_wall}, simulated t = '
                f'{rep.live_since_sim_time:.3f} s, {how} ({state}: last change p '
                f'{rep.change[0]:.2e}, q {rep.change[1]:.2e}){cached}')

    def diagnostic_values(self) -> dict[str, Any]:
        """Keys for ``/diagnostics``: live, live_since_*, settle_beats, settle_compute_s..."""
        rep = self.report
        return {'live': rep.live, 'live_since_sim_time': rep.live_since_sim_time,
                'live_since_wall': rep.live_since_wall or 'not yet', 'settle': rep.enabled,
                'settle_beats': rep.beats, 'settle_compute_s': rep.compute_s,
                'settle_change_p': rep.change[0], 'settle_change_q': rep.change[1],
                'settle_periodic': rep.periodic, 'settle_source': rep.source}

    def status(self) -> str:
        """Diagnostics message while not live."""
        return (f'settling to the periodic state: beat {self.report.beats}, last change p '
                f'{self.report.change[0]:.2e}')
