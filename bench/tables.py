"""Write measured tables into a docs page; each script owns one marked section of the page.

A section runs from ``<!-- KEY -->`` to ``<!-- /KEY -->``: writing it again replaces it and
leaves the other sections alone, so every bench script can update its own table
(``--markdown docs/benchmarks.md``) and the page never holds a figure typed by hand.
"""
from __future__ import annotations

import datetime
import os
from pathlib import Path
import platform
import re
import subprocess
from typing import Sequence

HEADERS = {
    'benchmarks.md': ('# Benchmarks\n\nEvery table below is written by the script named in its '
                      'section (`--markdown docs/benchmarks.md`); rerun the script (or `make '
                      'docs-tables`) to update it. Real-time factor: simulated seconds per wall '
                      'second, one core. The development machine is shared: each section names '
                      'the load average when it was written (above the core count, timings '
                      'stretch accordingly).\n'),
    'validation.md': ('# Validation\n\nWritten by `bench/validation.py --markdown '
                      'docs/validation.md`; rerun it to update.\n'),
    'studies.md': ('# Comparison studies\n\nWritten by `bench/studies.py --markdown '
                   'docs/studies.md`, which runs `hemo-sim compare` on the shipped cases; '
                   'rerun it to update.\n'),
}


def machine() -> str:
    """CPU model and core count (lscpu), the load average now and the Python version."""
    try:
        text = subprocess.run(['lscpu'], capture_output=True, text=True, check=True).stdout
        info = dict(line.split(':', 1) for line in text.splitlines() if ':' in line)
        cpu = f"{info['Model name'].strip()}, {info['CPU(s)'].strip()} cores"
    except (OSError, subprocess.CalledProcessError, KeyError):
        cpu = platform.processor() or 'unknown CPU'
    load = f', load average {os.getloadavg()[0]:.1f}' if hasattr(os, 'getloadavg') else ''
    return f'{cpu}{load}, Python {platform.python_version()}'


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A markdown table of ``rows`` (each cell formatted with str)."""
    lines = ['| ' + ' | '.join(header) + ' |', '| ' + ' | '.join('---' for _ in header) + ' |']
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def write_section(path: str | Path, key: str, title: str, command: str,
                  header: Sequence[str], rows: Sequence[Sequence[object]],
                  notes: Sequence[str] = ()) -> None:
    """Replace (or append) section ``key`` of page ``path`` with a table of ``rows``."""
    _replace(path, key, title, command,
             [markdown_table(header, rows), *(['', *notes] if notes else [])])


def write_block(path: str | Path, key: str, title: str, command: str, text: str) -> None:
    """Replace (or append) section ``key`` of page ``path`` with ``text`` as a code block."""
    _replace(path, key, title, command, ['```', text.rstrip('\n'), '```'])


def _replace(path: str | Path, key: str, title: str, command: str,
             content: Sequence[str]) -> None:
    path = Path(path)
    stamp = datetime.date.today().isoformat()
    body = '\n'.join([f'<!-- {key} -->', f'## {title}', '',
                      f'`{command}` on {machine()}, {stamp}.', '', *content,
                      f'<!-- /{key} -->'])
    text = path.read_text() if path.exists() else HEADERS.get(path.name, f'# {path.stem}\n')
    pattern = re.compile(rf'<!-- {re.escape(key)} -->.*?<!-- /{re.escape(key)} -->', re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: body, text)
    else:
        text = text.rstrip('\n') + '\n\n' + body + '\n'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    print(f'wrote section {key!r} of {path}')
