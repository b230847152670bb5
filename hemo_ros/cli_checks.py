"""Checks of `hemo-sim` arguments and output paths, made before anything is computed.

Every check fails with a message naming the option and the fix: argparse types for the
numbers (exit status 2 with the usage line), :func:`check_outputs` and
:func:`check_output_dir` (``ValueError``, exit status 1) for the files a command writes.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
from typing import Any, Callable, Optional, Sequence

from hemo_ros.io.paths import output_problem, writable_problem


def int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``lo..hi``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f'{value} is outside {lo}..{hi}')
        return value
    return parse


def positive_seconds(text: str) -> float:
    """An argparse type: a finite time > 0 [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number of seconds') from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f'{text} must be a finite time > 0 s')
    return value


def check_outputs(outputs: Sequence[tuple[str, Optional[Path]]],
                  inputs: Sequence[Optional[Path]] = ()) -> None:
    """Refuse output files that are special, unwritable, an input or another output.

    Parameters
    ----------
    outputs : sequence of (option, path or None)
        The files a command will write, by the option that names them (None: not written).
    inputs : sequence of path or None
        The files it reads (case, scenario, CSV, log).

    Raises
    ------
    ValueError
        Naming the option, the path and the fix.
    """
    read = {Path(p).resolve(): Path(p) for p in inputs if p is not None}
    seen: dict[Path, str] = {}
    for option, path in outputs:
        if path is None:
            continue
        path = Path(path)
        resolved = path.resolve()
        problem = output_problem(path)
        if not problem and resolved in read:
            problem = f'is the input {read[resolved]} (it would be overwritten)'
        if not problem and resolved in seen:
            problem = f'is also given to {seen[resolved]} (one would overwrite the other)'
        if problem:
            raise ValueError(f'{option} {path}: {problem}. Fix: give the path of a new or '
                             'regular file in a writable folder')
        seen[resolved] = option


def check_output_dir(option: str, path: Path) -> None:
    """Refuse an output folder that is an existing file or cannot be written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f'{option} {path}: exists and is not a folder. Fix: give a new '
                         'folder or an existing one')
    problem = writable_problem(path / 'x')
    if problem:
        raise ValueError(f'{option} {path}: {problem}. Fix: give a folder you can write to')


def check_run_outputs(args: argparse.Namespace, out: Path, *extra: tuple[str, Path]) -> None:
    """Refuse the outputs of ``hemo-sim run`` before it computes anything.

    ``--out``, ``--vitals`` and ``extra`` (option, path) pairs; the case and the scenario are
    its inputs.
    """
    vitals = getattr(args, 'vitals', None)
    check_outputs([('--out', out), ('--vitals', Path(vitals) if vitals else None), *extra],
                  [Path(args.case), Path(args.scenario) if getattr(args, 'scenario', None)
                   else None])


IMPLAUSIBLE = 4     # exit status: written, but outside the plausibility bands


def report_implausible(problems: list[str], beats: Sequence[Any] = ()) -> bool:
    """Say on stderr what of a written result is outside the plausibility bands; True if any."""
    from hemo_ros.patient.plausibility import beat_problems
    problems = problems + [text for b in beats for text in beat_problems(b)]
    if problems:
        more = f' (and {len(problems) - 5} more)' if len(problems) > 5 else ''
        print('hemo-sim: IMPLAUSIBLE: the result is written but is no physiological state: '
              + '; '.join(problems[:5]) + more + '. The bands: docs/case-file.md, '
              '"Plausibility bands"; check the inputs (signs, units, scenario sizes)',
              file=sys.stderr)
    return bool(problems)
