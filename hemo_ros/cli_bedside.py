"""``hemo-sim run ... --wfdb DIR``: the bedside monitor that records a run as WFDB."""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import TYPE_CHECKING, Optional

from hemo_ros.cli_checks import check_output_dir

if TYPE_CHECKING:
    from hemo_ros.bedside.record import RecordingMonitor
    from hemo_ros.patient.model import Model


def bedside_recorder(args: argparse.Namespace, model: 'Model', name: str,
                     respiration_rate: Optional[float] = None) -> Optional['RecordingMonitor']:
    """The bedside monitor that ``--wfdb`` records (None without it).

    Refuses, before the run, a case without the sites it reads and a folder that cannot take
    the record.
    """
    if not getattr(args, 'wfdb', None):
        return None
    from hemo_ros.bedside.monitor import BedsideMonitor
    from hemo_ros.bedside.record import RecordingMonitor, record_name
    check_output_dir('--wfdb', Path(args.wfdb))
    hea = Path(args.wfdb) / f'{record_name(name)}.hea'
    if hea.exists():
        raise ValueError(f'--wfdb {args.wfdb}: record {hea} exists already. Fix: give another '
                         'folder or remove that record')
    blocks = set(getattr(model, 'block_probe_names', ()))
    extra = [p if isinstance(p, str) else p.name for p in args.probe]
    try:
        monitor = BedsideMonitor(model, respiration_rate=respiration_rate,
                                 extra=[n for n in extra if n not in blocks])
    except ValueError as exc:
        raise ValueError(f'--wfdb: {exc}') from None
    return RecordingMonitor(monitor)


def write_bedside(args: argparse.Namespace, bedside: Optional['RecordingMonitor'],
                  name: str) -> None:
    """Write the ``--wfdb`` record of a run, if asked for."""
    if bedside is None:
        return
    from hemo_ros.bedside.record import record_name
    hea = bedside.write(args.wfdb, record_name(name),
                        comments=[f'hemo_ros {name}: ECG lead II, radial arterial line, PPG'])
    print(f'wrote WFDB record {hea} ({len(bedside.recorder.r_peaks)} beats annotated)',
          file=sys.stderr)
