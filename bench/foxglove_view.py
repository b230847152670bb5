"""Draw what a Foxglove layout's panels show, from a node's live Foxglove WebSocket stream.

There is no Foxglove app on a build machine, so this stands in for a screenshot: it reads a
layout file (``config/foxglove/hemo_node.json``: ``configById`` and the ``layout`` mosaic
tree), subscribes over the WebSocket (:mod:`hemo_ros.ros.foxglove_client`) to the topics its
panels name, records for a while and draws each panel with matplotlib where the mosaic puts
it: ``Plot`` panels against time (``xAxisVal: timestamp``) or against the array index of the
latest message (``index``, for ``data[:]`` paths), ``DiagnosticSummary`` as text. It is not
Foxglove's rendering, only the same data in the same arrangement.

Run: ``python -m bench.foxglove_view --url ws://127.0.0.1:8765 --layout
config/foxglove/hemo_node.json --seconds 10 -o docs/foxglove_view.png``.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
from pathlib import Path
import sys
from typing import Any, Optional, Sequence, Union

from hemo_ros.ros.foxglove_client import Received, collect
from hemo_ros.ros.messages import message_class


@dataclass
class Panel:
    """One panel: its id (``Kind!name``), config and place (x, y, width, height in 0..1)."""

    id: str
    config: dict
    rect: tuple[float, float, float, float]

    @property
    def kind(self) -> str:
        """Panel type, e.g. ``Plot``."""
        return self.id.split('!')[0]

    def topics(self) -> list[str]:
        """Topics this panel reads."""
        if self.kind == 'Plot':
            return [split_path(p['value'])[0] for p in self.config.get('paths', [])]
        if self.kind == 'DiagnosticSummary':
            return [self.config.get('topicToRender', '/diagnostics')]
        return []


def split_path(path: str) -> tuple[str, list[str], bool]:
    """``/topic.field.sub[:]`` -> (topic, [field, sub], whole array?)."""
    topic, _, fields = path.partition('.')
    every = fields.endswith('[:]')
    return topic, [f for f in fields.removesuffix('[:]').split('.') if f], every


def panels(layout: dict) -> list[Panel]:
    """The layout's panels with their rectangles in the figure.

    The mosaic splits ``first``/``second`` by ``direction`` (row: side by side, column: one
    above the other) at ``splitPercentage``.
    """
    out: list[Panel] = []

    def walk(node: Union[str, dict], rect: tuple[float, float, float, float]) -> None:
        if isinstance(node, str):
            out.append(Panel(node, layout['configById'].get(node, {}), rect))
            return
        x, y, w, h = rect
        f = node.get('splitPercentage', 50) / 100.0
        if node.get('direction', 'row') == 'row':
            walk(node['first'], (x, y, w * f, h))
            walk(node['second'], (x + w * f, y, w * (1 - f), h))
        else:   # column: first on top (figure y grows upwards)
            walk(node['first'], (x, y + h * (1 - f), w, h * f))
            walk(node['second'], (x, y, w, h * (1 - f)))
    walk(layout['layout'], (0.0, 0.0, 1.0, 1.0))
    return out


def _decode(got: Received) -> dict[str, list[tuple[int, Any]]]:
    from rclpy.serialization import deserialize_message
    out = {}
    for topic, items in got.messages.items():
        cls = message_class(got.channels[topic]['schemaName'])
        out[topic] = [(t, deserialize_message(data, cls)) for t, data in items]
    return out


def _field(msg: Any, fields: list[str]) -> Any:
    """The value at ``fields`` (names, each with an optional ``[index]``) of ``msg``."""
    for f in fields:
        name, _, index = f.partition('[')
        msg = getattr(msg, name)
        if index:
            msg = msg[int(index.rstrip(']'))]
    return msg


def _stamp_ns(msg: Any, log_time: int) -> int:
    header = getattr(msg, 'header', None)
    return header.stamp.sec * 10**9 + header.stamp.nanosec if header is not None else log_time


def _draw_plot(ax: Any, panel: Panel, data: dict, t0: int) -> int:
    used = 0
    index = panel.config.get('xAxisVal') == 'index'
    for p in panel.config.get('paths', []):
        topic, fields, _ = split_path(p['value'])
        items = data.get(topic, [])
        used += len(items)
        if not items:
            continue
        label = topic.strip('/').split('/', 1)[-1]
        if index:
            values = list(_field(items[-1][1], fields))
            ax.plot(range(len(values)), values, marker='.', label=label)
        else:
            ax.plot([(_stamp_ns(m, t) - t0) * 1e-9 for t, m in items],
                    [_field(m, fields) for _, m in items], label=label)
    missing = [split_path(p['value'])[0] for p in panel.config.get('paths', [])
               if not data.get(split_path(p['value'])[0])]
    if missing:
        ax.text(0.5, 0.5, 'no messages on\n' + '\n'.join(missing), transform=ax.transAxes,
                ha='center', va='center', fontsize=7, color='0.4')
    ax.set_xlabel('node index' if index else 't [s]', fontsize=7)
    if used:
        ax.legend(fontsize=6, loc='upper right')
    return used


def _draw_diagnostics(ax: Any, panel: Panel, data: dict) -> int:
    items = data.get(panel.topics()[0], [])
    ax.axis('off')
    if not items:
        ax.text(0.5, 0.5, f'no messages on {panel.topics()[0]}', ha='center', va='center')
        return 0
    lines = []
    for status in items[-1][1].status:
        level = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}.get(int.from_bytes(status.level,
                                                                               'little'), '?')
        lines.append(f'[{level}] {status.name}: {status.message}')
        keep = ('real_time_factor', 'sim_time', 'steps', 'step_overruns', 'beats',
                'rejected_messages', 'divergences')
        lines += [f'    {kv.key} = {kv.value}' for kv in status.values if kv.key in keep]
    ax.text(0.02, 0.95, '\n'.join(lines), va='top', family='monospace', fontsize=7,
            transform=ax.transAxes)
    return len(items)


def render(layout: dict, got: Received, out: Union[str, Path], caption: str = '') -> dict:
    """Draw the layout's panels from ``got`` into a PNG; {panel id: messages used}."""
    from hemo_ros.plotting import plt
    data = _decode(got)
    stamps = [_stamp_ns(m, t) for items in data.values() for t, m in items]
    t0 = min(stamps) if stamps else 0
    fig = plt.figure(figsize=(14, 9))
    used = {}
    for panel in panels(layout):
        x, y, w, h = panel.rect
        ax = fig.add_axes((x + 0.045 * w + 0.01, y * 0.94 + 0.07 * h, w * 0.9 - 0.02,
                           h * 0.94 * 0.78))
        title = panel.config.get('title') or (
            f'Diagnostic summary ({panel.topics()[0]})' if panel.kind == 'DiagnosticSummary'
            else panel.id)
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
        if panel.kind == 'Plot':
            used[panel.id] = _draw_plot(ax, panel, data, t0)
        elif panel.kind == 'DiagnosticSummary':
            used[panel.id] = _draw_diagnostics(ax, panel, data)
    if caption:
        fig.suptitle(caption, fontsize=9, y=0.995)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)       # panel places are the layout's: no tight_layout
    plt.close(fig)
    return used


def view(url: str, layout_path: Union[str, Path], seconds: float,
         out: Union[str, Path]) -> dict:
    """Record ``seconds`` [s] of the layout's topics from ``url`` and render them to ``out``."""
    layout = json.loads(Path(layout_path).read_text())
    topics = sorted({t for p in panels(layout) for t in p.topics()})
    got = collect(url, topics, seconds)
    caption = (f'{Path(layout_path).name} panels drawn with matplotlib from {seconds:g} s of '
               f'{url} (bench.foxglove_view; not a Foxglove screenshot)')
    return render(layout, got, out, caption)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m bench.foxglove_view``: record and draw; exit 1 if nothing came."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--url', default='ws://127.0.0.1:8765')
    ap.add_argument('--layout', default=str(Path(__file__).resolve().parents[2] / 'config'
                                            / 'foxglove' / 'hemo_node.json'))
    ap.add_argument('--seconds', type=float, default=10.0, help='recording time [s]')
    ap.add_argument('-o', '--out', default='foxglove_view.png')
    args = ap.parse_args(argv)
    used = view(args.url, args.layout, args.seconds, args.out)
    for panel, n in used.items():
        print(f'{panel}: {n} messages', file=sys.stderr)
    print(f'wrote {args.out}', file=sys.stderr)
    return 0 if any(used.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
