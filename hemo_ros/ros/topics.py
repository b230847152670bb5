"""The topic table of hemo_node: every topic it publishes or takes, written once.

Each :class:`Row` names a topic (relative, so it can be remapped; ``{name}`` stands for a
segment, probe or block token), its type, QoS, rate, units and meaning, and the group it is
made for (one topic per segment, per probe, ...). :func:`expand` turns the rows into the
topics of one node; :class:`TopicSet` creates their publishers and :class:`~hemo_ros.ros.sink.
Channel` s (resolved names), which the node's MCAP log, Foxglove bridge and ``network``
description all take from here. :func:`markdown_table` writes the table of ``docs/node.md``
(``test_ros_topics.py`` checks the file against it).
"""
from __future__ import annotations

from dataclasses import dataclass
import re
from typing import Any, Iterable, Optional

from rclpy.event_handler import PublisherEventCallbacks

from hemo_ros.io.messages import FLOW_TOPIC, WAVEFORM_TOPIC
from hemo_ros.patient.vitals import HEART_COLUMNS, PRESSURE_KINDS
from hemo_ros.ros import qos
from hemo_ros.ros.messages import message_class
from hemo_ros.ros.sink import Channel

ARRAY = 'std_msgs/msg/Float64MultiArray'
FLUID = 'sensor_msgs/msg/FluidPressure'
FLOAT = 'std_msgs/msg/Float64'
JOINT = 'sensor_msgs/msg/JointState'
STRING = 'std_msgs/msg/String'

#: Publishers of the per-segment, per-probe and per-block topics get no QoS event handlers.
#: rclpy gives each publisher two by default (they log a subscriber whose QoS or type does not
#: match; the subscriber's side logs it too), and the executor rebuilds its wait set from every
#: handler at each spin: the ~500 handlers of the adult case cost the node's main thread about
#: 50 ms CPU per simulated second (docs/benchmarks.md). The node-wide topics keep rclpy's.
NO_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)


@dataclass(frozen=True)
class Row:
    """One line of the topic table.

    Attributes
    ----------
    name : str
        Topic name as declared; ``{name}`` is the item's topic token.
    type_name : str
        ``pkg/msg/Type``.
    qos : str
        ``'sensor'``, ``'reliable'`` or ``'latched'`` (:mod:`hemo_ros.ros.qos`).
    rate : str
        How often it is published (or ``input``).
    units : str
        SI units of the values.
    description : str
        What it carries.
    each : str
        Group the row is made for: ``''`` once; a group of :class:`Items` otherwise.
    key : tuple of str
        Where the topic appears in the ``network`` description (``{name}``: the item's
        name as in the case); empty: not listed there.
    """

    name: str
    type_name: str
    qos: str
    rate: str
    units: str
    description: str
    each: str = ''
    key: tuple[str, ...] = ()

    @property
    def is_input(self) -> bool:
        """True for a topic the node subscribes to."""
        return self.rate == 'input'


_SEG, _PER_BEAT = 'segment_rate_hz', 'once per beat'
_HEART_UNITS = {'ejection_fraction': '-', 'end_diastolic_volume': 'm^3',
                'end_systolic_volume': 'm^3', 'central_venous_pressure': 'Pa',
                'mean_pulmonary_artery_pressure': 'Pa', 'blood_volume': 'm^3'}
_VITALS = (('heart_rate', 'Hz', '1 / beat length', ''),
           ('stroke_volume', 'm^3', 'inflow integrated over the beat', ''),
           ('cardiac_output', 'm^3/s', 'stroke volume / beat length', ''),
           ('pulse_wave_velocity', 'm/s', "foot to foot between the case's pwv_probes",
            'pulse_wave_velocity'))

#: Every topic of hemo_node, in the order the publishers are created.
ROWS: tuple[Row, ...] = (
    Row('segments/{name}/pressure', ARRAY, 'sensor', _SEG, 'Pa',
        "pressure at every node, one dim 'node', values ordered by the segment's 'z'",
        'segment', ('segments', '{name}', 'pressure')),
    Row('segments/{name}/flow', ARRAY, 'sensor', _SEG, 'm^3/s',
        "flow at every node, laid out as the pressure", 'segment', ('segments', '{name}', 'flow')),
    Row('segments/{name}/wall_shear_stress', ARRAY, 'sensor', _SEG, 'Pa',
        "wall shear stress, dim 'node' (axisymmetric segments)", 'axisymmetric_segment',
        ('segments', '{name}', 'wall_shear_stress')),
    Row('segments/{name}/hoop_stress', ARRAY, 'sensor', _SEG, 'Pa',
        "circumferential wall stress, dim 'node' (publish_wall_stress, 1D segments)",
        'wall_stress_segment', ('segments', '{name}', 'hoop_stress')),
    Row('probes/{name}/pressure', FLUID, 'sensor', 'publish_rate_hz', 'Pa',
        'pressure at the probe, stamped, frame_id = the probe', 'probe', ('probes', '{name}')),
    Row('probes/{name}/velocity_profile', ARRAY, 'sensor', _SEG, 'm, m/s',
        "2 x N, dims 'channel' = [r, u] and 'sample' (probes on axisymmetric segments)",
        'axisymmetric_probe', ('velocity_profiles', '{name}')),
    *(Row(f'probes/{{name}}/{kind}', FLUID, 'reliable', _PER_BEAT, 'Pa',
          f'{label} of the probe pressure over the beat, stamped at its end ([vitals]'
          '(#per-beat-vitals))', 'probe',
          ('vitals', 'probes', '{name}', kind))
      for kind, label in zip(PRESSURE_KINDS, ('max', 'min', 'time average'))),
    *(Row(f'vitals/{key}', FLOAT, 'reliable', _PER_BEAT, units, text, each,
          ('vitals', key)) for key, units, text, each in _VITALS),
    *(Row(f'vitals/{key}', FLOAT, 'reliable', _PER_BEAT, _HEART_UNITS[key],
          key.replace('_', ' '), 'heart', ('vitals', key))
      for key in HEART_COLUMNS),
    Row('blocks/{name}/pressure', FLUID, 'sensor', 'publish_rate_hz', 'Pa',
        'pressure of a probed chamber or compartment (circulation.probes; RA: the central '
        'venous pressure)', 'block',
        ('blocks', '{name}', 'pressure')),
    Row('blocks/{name}/volume', FLOAT, 'sensor', 'publish_rate_hz', 'm^3',
        'volume of a probed chamber', 'chamber', ('blocks', '{name}', 'volume')),
    Row('monitor/ecg', JOINT, 'sensor', '500 Hz', 'V',
        "ECG lead II, name ['II'], one message per sample, header.stamp = its time "
        '([bedside monitor](monitor.md))', 'monitor', ('monitor', 'II')),
    Row('monitor/abp', FLUID, 'sensor', '125 Hz', 'Pa',
        'radial arterial line, frame_id = the probe, one message per sample', 'monitor',
        ('monitor', 'ABP')),
    Row('monitor/pleth', JOINT, 'sensor', '125 Hz', '1',
        "PPG, name ['PLETH'], one message per sample", 'monitor', ('monitor', 'PLETH')),
    Row('monitor/r_peak', 'std_msgs/msg/Header', 'reliable', _PER_BEAT, 's',
        "stamp = the R peak (the left ventricle's activation onset), frame_id 'N'", 'monitor',
        ('monitor', 'r_peak')),
    Row('vitals/pulse_arrival_time', FLOAT, 'reliable', _PER_BEAT, 's',
        'R peak to PPG foot', 'monitor', ('monitor', 'pulse_arrival_time')),
    Row('vitals/pulse_transit_time', FLOAT, 'reliable', _PER_BEAT, 's',
        'aortic valve opening to PPG foot', 'monitor', ('monitor', 'pulse_transit_time')),
    Row('vitals/respiratory_rate', FLOAT, 'reliable', _PER_BEAT, 'Hz',
        'breathing rate, where the scenario models respiration', 'monitor',
        ('monitor', 'respiratory_rate')),
    Row('network', STRING, 'latched', 'once, at going live', '-',
        'JSON: segments with node positions z, topology, models, units and the names '
        'of these topics; published when the patient goes live'),
    Row('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'reliable', '1 Hz', '-',
        'status <node namespace>/hemo_node: solver: real-time factor, overruns, Newton '
        'iterations, rejected inputs, inlet source, divergences, settling ([divergence and '
        'timing](#divergence-and-timing))'),
    Row('/clock', 'rosgraph_msgs/msg/Clock', 'reliable', 'publish_rate_hz', 's',
        'simulated time (realtime:=false only)', 'simulated_clock'),
    Row(WAVEFORM_TOPIC, ARRAY, 'reliable', 'input', 's, m^3/s',
        "2 x N inlet cycle, dims 'channel' = [t, q] and 'sample' (refused with a heart)",
        key=('inputs', 'waveform')),
    Row(FLOW_TOPIC, FLOAT, 'reliable', 'input', 'm^3/s',
        'streamed inlet flow sample (refused with a heart)', key=('inputs', 'flow')),
    Row('scenario/action', STRING, 'reliable', 'input', '-',
        'one scenario action, JSON or YAML', key=('inputs', 'scenario_action')),
)

#: The rows by declared name.
BY_NAME = {row.name: row for row in ROWS}
WAVEFORM, FLOW, ACTION = (BY_NAME[n] for n in (WAVEFORM_TOPIC, FLOW_TOPIC, 'scenario/action'))
NETWORK, DIAGNOSTICS, CLOCK = (BY_NAME[n] for n in ('network', '/diagnostics', '/clock'))

#: Items = {group: names}: the segments, probes, ... a node makes rows for; a group that is
#: only on or off (``heart``, ``monitor``, ...) holds ``['']`` when on.
Items = dict[str, list[str]]


def topic_token(name: str) -> str:
    """A segment or probe name made valid as one ROS topic token."""
    token = re.sub(r'[^A-Za-z0-9_]', '_', name)
    return token if token and not token[0].isdigit() else f'n_{token}'


@dataclass(frozen=True)
class Topic:
    """One topic of a node: its row, the item it is for and its declared name."""

    row: Row
    item: str
    name: str


def expand(items: Items, rows: Iterable[Row] = ROWS) -> list[Topic]:
    """The topics of a node with these ``items``, in table order."""
    out = []
    for row in rows:
        for item in (items.get(row.each, []) if row.each else ['']):
            out.append(Topic(row, item, row.name.format(name=topic_token(item))))
    return out


def describe(topics: Iterable[Topic]) -> dict[str, Any]:
    """The ``topics`` entry of the ``network`` description: declared names by ``Row.key``."""
    out: dict[str, Any] = {}
    for topic in topics:
        if not topic.row.key:
            continue
        *path, last = (part.format(name=topic.item) for part in topic.row.key)
        node = out
        for part in path:
            node = node.setdefault(part, {})
        node[last] = topic.name
    return out


class TopicSet:
    """The publishers and channels of a node's topics (subscriptions are the node's own).

    Parameters
    ----------
    node : rclpy Node
        Creates the publishers and resolves the names (namespace and remapping).
    items : Items
        What the rows are made for.
    depth : int
        History depth of the sensor and reliable profiles.
    """

    def __init__(self, node: Any, items: Items, depth: int) -> None:
        self.profiles = {'sensor': qos.sensor_qos(depth), 'reliable': qos.reliable_qos(depth),
                         'latched': qos.latched_qos()}
        self.topics = expand(items)
        self.channels: dict[tuple[str, str], Channel] = {}
        for t in self.topics:
            publisher = None if t.row.is_input else node.create_publisher(
                message_class(t.row.type_name), t.name, self.profiles[t.row.qos],
                event_callbacks=NO_EVENTS if t.item else None)
            resolved = (publisher.topic_name if publisher is not None
                        else node.resolve_topic_name(t.name))
            self.channels[t.row.name, t.item] = Channel(resolved, t.row.type_name, publisher)

    def each(self, row: Row) -> dict[str, Channel]:
        """{item: channel} of one row."""
        return {item: ch for (name, item), ch in self.channels.items() if name == row.name}

    def get(self, row: Row, item: str = '') -> Optional[Channel]:
        """The channel of ``row`` for ``item``, None if this node has no such topic."""
        return self.channels.get((row.name, item))

    def register(self, log: Any = None, bridge: Any = None) -> None:
        """Add every channel to the MCAP log and every output to the Foxglove bridge."""
        for t in self.topics:
            channel = self.channels[t.row.name, t.item]
            if log is not None:
                log.add_channel(channel.topic, channel.type_name,
                                qos.qos_yaml(self.profiles[t.row.qos]))
            if bridge is not None and not t.row.is_input:
                bridge.add_channel(channel.topic, channel.type_name)

    def description(self) -> dict[str, Any]:
        """Declared names of this node's topics, as listed in the ``network`` description."""
        return describe(self.topics)


_GROUPS = {'': '', 'segment': 'each segment',
           'axisymmetric_segment': 'each axisymmetric segment',
           'wall_stress_segment': 'each segment', 'probe': 'each probe',
           'axisymmetric_probe': 'each probe on an axisymmetric segment',
           'pulse_wave_velocity': "cases with pwv_probes", 'heart': 'a case with a heart',
           'block': 'each probed block', 'chamber': 'each probed chamber',
           'monitor': 'bedside_monitor (radial probe and outlet)',
           'simulated_clock': 'realtime:=false'}


def markdown_table(rows: Iterable[Row] = ROWS) -> str:
    """The topic table of ``docs/node.md`` (Markdown), one line per row."""
    lines = ['| topic | type | QoS | rate | units | for | description |',
             '|---|---|---|---|---|---|---|']
    for r in rows:
        name = r.name.replace('{name}', '<name>')
        lines.append(f'| `{name}` | `{r.type_name}` | {r.qos} | {r.rate} | {r.units} | '
                     f'{_GROUPS[r.each]} | {r.description} |')
    return '\n'.join(lines) + '\n'
