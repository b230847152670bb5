"""Bedside-monitor topics of hemo_node: ECG, arterial line and PPG, one message per sample.

Topics (rows of :mod:`hemo_ros.ros.topics`; SI units; sensor QoS for the waveforms, reliable
for the beats)::

    monitor/ecg        sensor_msgs/JointState, 500 Hz: name ['II'], position [V] (lead II)
    monitor/abp        sensor_msgs/FluidPressure, 125 Hz [Pa]: the radial arterial line
    monitor/pleth      sensor_msgs/JointState, 125 Hz: name ['PLETH'], position [1] (PPG)
    monitor/r_peak     std_msgs/Header, once per beat: stamp = the R peak, frame_id 'N'
    vitals/pulse_arrival_time   std_msgs/Float64 [s], once per beat: R peak to PPG foot
    vitals/pulse_transit_time   std_msgs/Float64 [s], once per beat: aortic valve opening
                                (foot of the flow into the arteries) to PPG foot, i.e. the
                                arrival time less the pre-ejection period
    vitals/respiratory_rate     std_msgs/Float64 [Hz], once per beat, where the scenario
                                models respiration (its variability)

Why these types: each sample is its own message whose ``header.stamp`` is the sample's time,
so ROS tools, Foxglove and PlotJuggler plot the waveforms against their true times however
the messages are batched on the way. ``FluidPressure`` is the standard type of a pressure;
ROS has no standard stamped voltage or unitless scalar, and ``JointState`` is the standard
stamped vector of named float64 channels (a 12-lead ECG would add names, not a new type).
Samples come from :class:`~hemo_ros.bedside.monitor.BedsideMonitor`, which follows every
solver step; they are sent with the next frame.
"""
from __future__ import annotations

from functools import partial
from typing import Any, Callable, Optional

from hemo_ros.bedside.monitor import ARTERIAL_RATE, ECG_RATE, MonitorChunk
from hemo_ros.io import cdr
from hemo_ros.ros.sink import Channel, Sink
from hemo_ros.ros.topics import BY_NAME, TopicSet

#: Signal of the bedside monitor -> its row of the topic table.
WAVEFORMS = {'II': BY_NAME['monitor/ecg'], 'ABP': BY_NAME['monitor/abp'],
             'PLETH': BY_NAME['monitor/pleth']}
BEATS = {key: BY_NAME[name] for key, name in (
    ('r_peak', 'monitor/r_peak'), ('pulse_arrival_time', 'vitals/pulse_arrival_time'),
    ('pulse_transit_time', 'vitals/pulse_transit_time'),
    ('respiratory_rate', 'vitals/respiratory_rate'))}


class MonitorTopics:
    """The bedside monitor's channels of a node's :class:`~hemo_ros.ros.topics.TopicSet`.

    ``sites`` = (arterial-line probe, PPG outlet vessel) of the case
    (:func:`~hemo_ros.bedside.monitor.finger_sites`); ``respiration_rate`` [Hz] is the
    scenario's breathing rate, None where it models none.
    """

    def __init__(self, topics: TopicSet, sites: tuple[str, str],
                 respiration_rate: Optional[float] = None) -> None:
        self.sites = sites
        self.respiration_rate = respiration_rate
        self.waves: dict[str, Channel] = {key: topics.get(row) for key, row in WAVEFORMS.items()}
        self.beats: dict[str, Channel] = {key: topics.get(row) for key, row in BEATS.items()}

    def description(self) -> dict:
        """What the ``monitor`` entry of the ``network`` description says beside the topics."""
        return {
            'rates_hz': {'II': ECG_RATE, 'ABP': ARTERIAL_RATE, 'PLETH': ARTERIAL_RATE},
            'units': {'II': 'V', 'ABP': 'Pa', 'PLETH': '1', 'pulse_arrival_time': 's',
                      'pulse_transit_time': 's', 'respiratory_rate': 'Hz'},
            'sites': {'ABP': f'probe {self.sites[0]}',
                      'PLETH': f'Windkessel compliance at the outlet of {self.sites[1]}'},
            'stamp': "each sample's header.stamp is its time; sample k of a rate f lies on "
                     'the grid k / f of the model time',
            'definition': 'II: McSharry et al. 2003 ECG model, R peak at the left '
                          "ventricle's activation onset; PLETH: blood stored in the finger "
                          "bed's Windkessel compliance over what it holds at 100 mmHg; "
                          'pulse arrival time: R peak to the PPG foot (intersecting tangents); '
                          'pulse transit time: aortic valve opening to the PPG foot; '
                          'respiratory rate: only where a scenario models respiration'}

    def publish(self, chunk: Optional[MonitorChunk], sink: Sink,
                stamp_ns: Callable[[float], int]) -> None:
        """Queue a chunk's samples and beats, each stamped ``stamp_ns(its time)``."""
        if chunk is None:
            return
        for key, channel in self.waves.items():
            s = chunk.signals[key]
            stamps = [stamp_ns(t) for t in s.t.tolist()]
            if key == 'ABP':
                frame_id, encode = self.sites[0], cdr.fluid_pressure
            else:
                frame_id, encode = key, cdr.joint_state
            sink.put_all([(channel, encode(v, t_ns, frame_id), t_ns)
                          for v, t_ns in zip(s.values.tolist(), stamps)])
        beats = self.beats
        for r in chunk.r_peaks:
            sink.put(beats['r_peak'], partial(cdr.header, stamp_ns(r), 'N'), stamp_ns(r))
        for r, pat, ptt in chunk.pulse_arrival:
            t_ns = stamp_ns(r + pat)
            sink.put(beats['pulse_arrival_time'], cdr.float64(pat), t_ns)
            if ptt is not None:
                sink.put(beats['pulse_transit_time'], cdr.float64(ptt), t_ns)
            if self.respiration_rate:
                sink.put(beats['respiratory_rate'], cdr.float64(self.respiration_rate), t_ns)


def respiration_rate(player: Optional[Any]) -> Optional[float]:
    """Breathing frequency [Hz] of a scenario player's variability, None if it has none."""
    variability = getattr(player, 'variability', None)
    return None if variability is None else float(variability.resp[0])
