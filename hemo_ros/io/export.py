"""Export a hemo_node MCAP log to CSV tables and PNG plots (``hemo-sim export FILE.mcap``).

Needs no ROS installation: messages are decoded with ``mcap_ros2`` from the schemas stored in
the file. Topics are named as the node declared them (``probes/mid/pressure``): a log holds
resolved names (``/bed7/probes/mid/pressure``, as rosbag2 records them), older logs relative
ones, and both export alike (:func:`node_namespace`). Times in every table are seconds since
the ``network`` description, which the node publishes when the patient goes live, at its
first sample (logs without one: since the first message). A file that was never closed
(writer killed) is read up to its last complete record
(:func:`hemo_ros.io.mcap_recover.read_mcap`).

Files written to ``out_dir``:

- ``<topic>.csv`` for each ``Float64MultiArray`` topic with a ``node`` dim: ``t`` then one
  column per node (``node_0`` ...), SI values; ``/`` in topic names becomes ``__``;
- ``<topic>.csv`` for ``FluidPressure`` (``t, pressure``), ``Float64`` (``t, value``) and
  ``DiagnosticArray`` topics (``t`` then one column per key);
- ``inlet__waveform.csv``: every accepted waveform as rows ``t_log, index, t, q``;
- ``network.json``: the node's network description;
- ``probes.png`` (probe pressures in mmHg) and ``segment_<name>.png`` (pressure and flow at the
  proximal, middle and distal node of each segment), drawn over the last ``PLOT_SECONDS`` of
  the exported time (a long log would draw each beat into a solid block);
- ``vitals.png``: the per-beat vitals over time (systolic, diastolic and mean pressure per probe
  in mmHg, heart rate in 1/min, stroke volume in ml, cardiac output in l/min, pulse wave
  velocity in m/s), when the log holds them, over the whole exported time.

``window=(start, end)`` exports only the messages logged in that time [s] (every file; the
``network`` description is always kept); without it every message, in the same files.
``progress`` is called with a line of text every ``PROGRESS_EVERY`` decoded messages.
"""
from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Union

import numpy as np

from hemo_ros.io.mcap_recover import McapContents, decoded_messages, read_mcap
from hemo_ros.io.messages import WAVEFORM_TOPIC
from hemo_ros.units import MMHG

PLOT_SECONDS = 5.0          # time span of probes.png and segment_<name>.png [s]
PROGRESS_EVERY = 200_000    # decoded messages between two progress lines
Window = Optional[tuple[float, float]]


def node_namespace(topics: Iterable[str]) -> str:
    """Namespace of the node that wrote a log, with its trailing ``/``, from its ``network``.

    ``'/bed7/'`` for ``/bed7/network``, ``'/'`` for ``/network``; ``''`` when the log has no
    ``network`` or names it relatively (logs written before channels carried resolved names).
    """
    for topic in topics:
        if topic.endswith('/network'):
            return topic[:-len('network')]
    return ''


def relative_topic(topic: str, namespace: str) -> str:
    """``topic`` as the node declared it: without ``namespace`` (absolute names outside it)."""
    return topic[len(namespace):] if namespace and topic.startswith(namespace) else topic


def same_topic(logged: str, wanted: str) -> bool:
    """True if a log's channel ``logged`` is the topic ``wanted``.

    Equal names match; a relative name on either side matches the absolute name that ends
    with it (``probes/mid/pressure`` and ``/bed7/probes/mid/pressure``), so a relative name
    finds a topic in logs of any namespace and in old logs of relative names.
    """
    if logged == wanted:
        return True
    if not wanted.startswith('/'):
        return logged.endswith('/' + wanted)
    return not logged.startswith('/') and wanted.endswith('/' + logged)


def _network_ids(found: McapContents) -> set[int]:
    """Channel ids of the ``network`` description (any namespace)."""
    return {c.id for c in found.channels.values()
            if c.topic == 'network' or c.topic.endswith('/network')}


def _origin_ns(found: McapContents) -> int:
    """Log time of the first ``network`` message, else of the first message [ns]."""
    ids = _network_ids(found)
    times = [m.log_time for m in found.messages if m.channel_id in ids] \
        or [m.log_time for m in found.messages]
    return min(times) if times else 0


def _by_topic(found: McapContents, keep: Callable[[int], bool],
              progress: Callable[[str], None]) -> dict[str, tuple[str, list[tuple[int, Any]]]]:
    """{declared topic: (schema name, [(log_time_ns, decoded message)])} in log-time order.

    Only messages whose log time passes ``keep`` (and every ``network`` message) are decoded.
    """
    out: dict[str, tuple[str, list]] = {}
    ids = _network_ids(found)
    wanted = [m for m in found.messages if m.channel_id in ids or keep(m.log_time)]
    for k, (schema, channel, message, decoded) in enumerate(
            decoded_messages(dataclasses.replace(found, messages=wanted)), 1):
        out.setdefault(channel.topic, (schema.name, []))[1].append((message.log_time, decoded))
        if k % PROGRESS_EVERY == 0:
            progress(f'decoded {k} of {len(wanted)} messages')
    namespace = node_namespace(out)
    return {relative_topic(topic, namespace): items for topic, items in out.items()}


def _file_name(topic: str) -> str:
    return topic.strip('/').replace('/', '__')


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> Path:
    with open(path, 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _table(schema: str, items: list, t0: int) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of one topic, or ([], []) if the type is not tabulated."""
    t = [(ns - t0) * 1e-9 for ns, _ in items]
    msgs = [m for _, m in items]
    if schema == 'std_msgs/msg/Float64MultiArray' and msgs[0].layout.dim \
            and msgs[0].layout.dim[0].label == 'node':
        n = len(msgs[0].data)
        return (['t'] + [f'node_{i}' for i in range(n)],
                [[ti, *m.data] for ti, m in zip(t, msgs) if len(m.data) == n])
    if schema == 'sensor_msgs/msg/FluidPressure':
        return ['t', 'pressure'], [[ti, m.fluid_pressure] for ti, m in zip(t, msgs)]
    if schema == 'std_msgs/msg/Float64':
        return ['t', 'value'], [[ti, m.data] for ti, m in zip(t, msgs)]
    if schema == 'diagnostic_msgs/msg/DiagnosticArray':
        keys = [kv.key for kv in msgs[0].status[0].values] if msgs[0].status else []
        rows = []
        for ti, m in zip(t, msgs):
            values = {kv.key: kv.value for kv in m.status[0].values} if m.status else {}
            rows.append([ti, *(values.get(k, '') for k in keys)])
        return ['t', *keys], rows
    return [], []


def _last_seconds(rows: list, t_end: float) -> np.ndarray:
    """The rows (time in column 0) of the last ``PLOT_SECONDS`` before ``t_end``."""
    a = np.array(rows, dtype=float)
    return a[a[:, 0] >= t_end - PLOT_SECONDS]


def _plot_end(tables: dict, prefix: str) -> float:
    """Latest time in the tables whose topic starts with ``prefix`` [s]."""
    return max((rows[-1][0] for k, rows in tables.items() if k.startswith(prefix) and rows),
               default=0.0)


def _plot_probes(tables: dict, out_dir: Path) -> list[Path]:
    from hemo_ros.plotting import plt, save_figure
    probes = {k: v for k, v in tables.items()
              if k.startswith('probes/') and k.endswith('/pressure') and v}
    if not probes:
        return []
    t_end = _plot_end(probes, 'probes/')
    fig, ax = plt.subplots(figsize=(8, 4))
    for topic, rows in sorted(probes.items()):
        a = _last_seconds(rows, t_end)
        ax.plot(a[:, 0], a[:, 1] / MMHG, label=topic.split('/')[1])
    ax.set(xlabel='t [s]', ylabel='pressure [mmHg]',
           title=f'Probe pressures, the last {PLOT_SECONDS:g} s')
    ax.legend()
    return [save_figure(fig, out_dir / 'probes.png', dpi=100)]


VITAL_PANELS = (('heart_rate', 'heart rate [1/min]', 60.0),
                 ('stroke_volume', 'stroke volume [ml]', 1e6),
                 ('cardiac_output', 'cardiac output [l/min]', 6e4),
                 ('pulse_wave_velocity', 'PWV [m/s]', 1.0))


def _plot_vitals(tables: dict, out_dir: Path) -> list[Path]:
    """``vitals.png``: one point per beat (at its end) of each vitals topic."""
    from hemo_ros.plotting import plt, save_figure
    panels = [p for p in VITAL_PANELS if tables.get(f'vitals/{p[0]}')]
    names = sorted({k.split('/')[1] for k in tables
                    if k.startswith('probes/') and k.endswith('/systolic')})
    if not panels and not names:
        return []
    fig, axes = plt.subplots(1 + len(panels), 1, figsize=(8, 2.0 + 1.6 * len(panels)),
                             sharex=True, squeeze=False)
    ax = axes[0, 0]
    for i, name in enumerate(names):
        for kind, style in (('systolic', '-'), ('mean', '--'), ('diastolic', ':')):
            a = np.array(tables[f'probes/{name}/{kind}'], dtype=float)
            ax.plot(a[:, 0], a[:, 1] / MMHG, style, color=f'C{i}', marker='.', markersize=3,
                    label=name if kind == 'systolic' else None)
    ax.set(ylabel='pressure [mmHg]',
           title='Per-beat vitals: systolic (solid), mean (dashed), diastolic (dotted)')
    ax.legend(fontsize='small', ncol=len(names))
    for ax, (key, label, scale) in zip(axes[1:, 0], panels):
        a = np.array(tables[f'vitals/{key}'], dtype=float)
        ax.plot(a[:, 0], a[:, 1] * scale, marker='.', markersize=3, color='k')
        ax.set(ylabel=label)
    for ax in axes[:, 0]:
        _steady_axis(ax)
    axes[-1, 0].set_xlabel('t [s]')
    return [save_figure(fig, out_dir / 'vitals.png', dpi=100)]


def _steady_axis(ax: Any, rel: float = 0.02) -> None:
    """No offset, and a y span of at least ``rel`` of the level: round-off is no trend.

    A steady patient's vitals differ from beat to beat by round-off (1e-10 of the value);
    autoscaled with an offset (``1e-10+8.78411567``) that reads as a trend.
    """
    ax.ticklabel_format(axis='y', useOffset=False)
    lo, hi = ax.dataLim.y0, ax.dataLim.y1
    half = 0.5 * rel * max(abs(lo), abs(hi))
    if np.isfinite(half) and hi - lo < 2.0 * half:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - half, mid + half)


def _plot_segments(tables: dict, out_dir: Path) -> list[Path]:
    from hemo_ros.plotting import plt, save_figure
    names = sorted({k.split('/')[1] for k in tables if k.startswith('segments/')})
    t_end = _plot_end(tables, 'segments/')
    paths = []
    for name in names:
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for ax, (qty, unit, scale) in zip(axes, (('pressure', 'mmHg', 1 / MMHG),
                                                 ('flow', 'mL/s', 1e6))):
            rows = tables.get(f'segments/{name}/{qty}')
            if not rows:
                continue
            a = _last_seconds(rows, t_end)
            n = a.shape[1] - 1
            for idx, label in ((0, 'proximal'), (n // 2, 'middle'), (n - 1, 'distal')):
                ax.plot(a[:, 0], a[:, 1 + idx] * scale, label=label)
            ax.set(ylabel=f'{qty} [{unit}]')
            ax.legend(loc='upper right')
        axes[0].set_title(f'Segment {name}, the last {PLOT_SECONDS:g} s')
        axes[1].set_xlabel('t [s]')
        paths.append(save_figure(fig, out_dir / f'segment_{name}.png', dpi=100))
    return paths


def export_mcap(path: Union[str, Path, McapContents], out_dir: Union[str, Path],
                window: Window = None,
                progress: Optional[Callable[[str], None]] = None) -> list[Path]:
    """Write CSV tables and PNG plots of a hemo_node MCAP log.

    Parameters
    ----------
    path : str, Path or McapContents
        The ``.mcap`` file (closed or not), or what :func:`read_mcap` read from it.
    out_dir : str or Path
        Output directory (created).
    window : (float, float), optional
        Export only messages logged from ``start`` to ``end`` [s] after the ``network``
        description (the tables' time base); default: all.
    progress : callable(str), optional
        Called with a line of progress while decoding.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ValueError
        If the file (or the window) holds no messages.
    """
    found = path if isinstance(path, McapContents) else read_mcap(path)
    out_dir = Path(out_dir)
    t0 = _origin_ns(found)
    keep = ((lambda ns: True) if window is None else
            (lambda ns: window[0] <= (ns - t0) * 1e-9 <= window[1]))
    topics = _by_topic(found, keep, progress or (lambda text: None))
    if not topics:
        raise ValueError(f'{found.path}: no messages to export; is it a hemo_node MCAP log?')
    if window is not None and set(topics) <= {'network'}:
        raise ValueError(f'{found.path}: no messages from {window[0]:g} to {window[1]:g} s. '
                         'Fix: give --start/--end within the log')
    out_dir.mkdir(parents=True, exist_ok=True)
    written, tables = [], {}
    for topic, (schema, items) in sorted(topics.items()):
        if topic == 'network':
            written.append(out_dir / 'network.json')
            written[-1].write_text(json.dumps(json.loads(items[-1][1].data), indent=1))
        elif topic == WAVEFORM_TOPIC:
            written.append(_write_waveforms(out_dir, items, t0))
        else:
            header, rows = _table(schema, items, t0)
            if header:
                tables[topic] = rows
                written.append(_write_csv(out_dir / f'{_file_name(topic)}.csv', header, rows))
    return (written + _plot_probes(tables, out_dir) + _plot_vitals(tables, out_dir)
            + _plot_segments(tables, out_dir))


def _write_waveforms(out_dir: Path, items: list, t0: int) -> Path:
    """``inlet__waveform.csv``: every accepted waveform as rows ``t_log, index, t, q``."""
    rows = []
    for ns, m in items:
        d = np.asarray(m.data, dtype=float)[m.layout.data_offset:]
        n = len(d) // 2
        rows += [[(ns - t0) * 1e-9, i, d[i], d[n + i]] for i in range(n)]
    return _write_csv(out_dir / 'inlet__waveform.csv', ['t_log', 'index', 't', 'q'], rows)
