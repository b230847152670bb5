"""Run one virtual subject to a periodic beat: its indices row and its waveform file.

This is the task a Dask worker executes (:func:`run_subject`). It never raises for a subject
that fails: a case the factors make invalid, a step that diverges or a run that never becomes
periodic gives a row with that ``status`` and the ``reason``, so the cohort goes on.
"""
from __future__ import annotations

import os
from pathlib import Path
import socket
import time

import numpy as np

from hemo_ros.cohort.design import Design, Subject
from hemo_ros.cohort.indices import subject_indices
from hemo_ros.cohort.waveforms import read_row, write_waveforms
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.patient.model import build_model
from hemo_ros.patient.runner import PeriodicResult, run_periodic

#: Status values of subjects.csv.
STATUSES = ('ok', 'invalid', 'diverged', 'not_periodic', 'error')
#: One line per finished computation, in the cohort directory.
COMPUTED_LOG = 'computed.log'
#: How often [s] a task waiting for another task's subject looks for its file.
CLAIM_POLL = 0.2
#: Age [s] after which a claim from another host is taken for that of a lost worker.
CLAIM_STALE = 3600.0


def failed_row(subject: Subject, status: str, reason: str, beats: int = 0) -> dict:
    """Row of a subject without indices."""
    return {'subject': subject.id, 'status': status, 'reason': reason, 'beats': beats,
            **subject.factors}


def simulate(design: Design, subject: Subject) -> tuple[dict, PeriodicResult | None]:
    """(row, periodic result or None) of one subject; the row has no indices if it failed."""
    try:
        case = design.subject_case(subject)
    except ValueError as exc:
        return failed_row(subject, 'invalid', str(exc)), None
    try:
        result = run_periodic(build_model(case))
    except SolverDivergence as exc:
        return failed_row(subject, 'diverged', str(exc)), None
    if not np.all(np.isfinite(result.last.values)):
        return failed_row(subject, 'diverged', 'non-finite values in the last beat',
                          result.cycles), None
    if not result.converged:
        p_err, q_err = result.errors[-1]
        return failed_row(subject, 'not_periodic', f'not periodic after {result.cycles} beats '
                          f'(last change p {p_err:.2e}, q {q_err:.2e}; {result.worst})',
                          result.cycles), result
    row = failed_row(subject, 'ok', '', result.cycles)
    row.update(subject_indices(case, result.last, result.probe_names, design.central_probe))
    return row, result


def run_subject(design: Design, subject: Subject, out_dir: str) -> dict:
    """Simulate ``subject``, write ``out_dir/waveforms/<id>.h5`` and return its row.

    Idempotent: a subject whose file exists is not simulated again (its row is read back),
    and while another task holds the subject's claim (a task of a killed run still running
    on the cluster, or a duplicate) this one waits for that task's file. The row also carries
    ``compute_seconds`` (wall time of the simulation, 0 when read back), which the driver
    reports but does not put in the table.
    """
    path = Path(out_dir) / 'waveforms' / f'{subject.id}.h5'
    path.parent.mkdir(parents=True, exist_ok=True)
    while not path.exists():
        if claim(path):
            try:
                return compute_subject(design, subject, path)
            finally:
                release(path)
        time.sleep(CLAIM_POLL)
    return {**read_row(path), 'compute_seconds': 0.0}


def compute_subject(design: Design, subject: Subject, path: Path) -> dict:
    """Simulate ``subject``, write its file at ``path``, log it; the row with its time."""
    start = time.perf_counter()
    row, result = simulate(design, subject)
    seconds = time.perf_counter() - start
    write_waveforms(path, row, result.last if row['status'] == 'ok' else None,
                    result.probe_names if result else (), seconds)
    log_computation(path.parent.parent, subject.id, row['status'], seconds)
    return {**row, 'compute_seconds': seconds}


def claim_path(path: Path) -> Path:
    """The claim file of the subject whose waveform file is ``path``."""
    return path.with_name(f'.{path.stem}.claim')


def claim(path: Path) -> bool:
    """Claim a subject for this process (O_EXCL file); False if a live task holds it.

    A claim left by a process of this host that no longer runs (a killed local cluster), or
    older than ``CLAIM_STALE``, is taken over; a newer one from another host is trusted.
    """
    lock = claim_path(path)
    owner = f'{socket.gethostname()}:{os.getpid()}'
    try:
        fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        try:
            host, pid = lock.read_text().rsplit(':', 1)
        except (OSError, ValueError):
            return False                  # being written, or just released: look again
        stale = time.time() - lock.stat().st_mtime > CLAIM_STALE if lock.exists() else False
        if stale or (host == socket.gethostname() and not pid_alive(int(pid))):
            lock.unlink(missing_ok=True)
            return claim(path)
        return False
    os.write(fd, owner.encode())
    os.close(fd)
    return True


def release(path: Path) -> None:
    """Drop this process's claim on the subject of ``path``."""
    claim_path(path).unlink(missing_ok=True)


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this host still runs."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def log_computation(out: Path, subject: str, status: str, seconds: float) -> None:
    """Append ``subject status seconds host:pid`` to ``out/computed.log``.

    One line per finished computation, by whichever worker ran it (a single short append,
    which POSIX keeps whole), so a resumed cohort can be checked to compute each subject once.
    """
    line = f'{subject} {status} {seconds:.3f} {socket.gethostname()}:{os.getpid()}\n'
    fd = os.open(out / COMPUTED_LOG, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)
