"""Per-beat vitals topics of hemo_node: one message per beat, stamped at the end of the beat.

Topics (rows of :mod:`hemo_ros.ros.topics`; relative names; SI units; reliable QoS)::

    probes/<name>/systolic, probes/<name>/diastolic, probes/<name>/mean
                                   sensor_msgs/FluidPressure [Pa], max / min / time average
    vitals/heart_rate              std_msgs/Float64 [Hz], 1 / beat length
    vitals/stroke_volume           std_msgs/Float64 [m^3], inflow integrated over the beat
    vitals/cardiac_output          std_msgs/Float64 [m^3/s], stroke volume / beat length
    vitals/pulse_wave_velocity     std_msgs/Float64 [m/s], foot to foot between the case's
                                   ``pwv_probes`` (cases that name them; a beat without a
                                   clear foot publishes none)
    vitals/{ejection_fraction, end_diastolic_volume, end_systolic_volume,
            central_venous_pressure, mean_pulmonary_artery_pressure, blood_volume}
                                   std_msgs/Float64 [-, m^3, m^3, Pa, Pa, m^3], a case with a
                                   heart only (:data:`~hemo_ros.patient.vitals.HEART_COLUMNS`;
                                   stroke volume and output then from the aortic valve)

The values come from :class:`~hemo_ros.patient.vitals.BeatMonitor`, fed by the solver thread
at every time step (not only the published samples), and are published with the next frame.
A beat outside the plausibility bands (:func:`~hemo_ros.patient.plausibility.beat_problems`,
docs/case-file.md) publishes none of its vitals: it is counted, and the node reports it on
``/diagnostics`` (WARN, with the band's text); the stamped probe pressures go on.
"""
from __future__ import annotations

import threading
from typing import Any, Callable, Sequence

from hemo_ros.case import Case
from hemo_ros.io import cdr
from hemo_ros.patient.plausibility import beat_problems
from hemo_ros.patient.vitals import HEART_COLUMNS, PRESSURE_KINDS, BeatVitals, pwv_pair
from hemo_ros.ros.sink import Channel, Sink
from hemo_ros.ros.topics import BY_NAME, ROWS, TopicSet

PWV = 'pulse_wave_velocity'
#: The rows of the per-beat scalars: ``vitals/<key>``, listed under ``vitals`` in ``network``.
SCALAR_ROWS = tuple(r for r in ROWS if r.key[:1] == ('vitals',) and len(r.key) == 2)
UNITS = {'systolic': 'Pa', 'diastolic': 'Pa', 'mean': 'Pa',
         **{r.key[1]: r.units for r in SCALAR_ROWS}}


class VitalsTopics:
    """The per-beat vitals channels of a node's :class:`~hemo_ros.ros.topics.TopicSet`."""

    def __init__(self, case: Case, topics: TopicSet) -> None:
        self.pair = pwv_pair(case)
        self.pressure: dict[str, dict[str, Channel]] = {
            kind: topics.each(BY_NAME[f'probes/{{name}}/{kind}']) for kind in PRESSURE_KINDS}
        self.scalars = {row.key[1]: topics.get(row) for row in SCALAR_ROWS
                        if topics.get(row) is not None}
        self._lock = threading.Lock()
        self.implausible = 0            # beats withheld so far
        self.last_problem = ''          # what the last withheld beat had outside its band
        self.last_beat_implausible = False

    def description(self) -> dict:
        """What the ``vitals`` entry of the ``network`` description says beside the topics."""
        desc: dict[str, Any] = {
            'units': UNITS,
            'stamp': 'end of the beat (the start of the next one), on the time base of the '
                     'probe pressures; one message per beat',
            'definition': 'systolic / diastolic / mean: max / min / time average of the probe '
                          'pressure over the beat, from every solver step; beats delimited by '
                          "the inlet's beat clock; stroke volume: total inflow integrated over "
                          'the beat'}
        if self.pair:
            near, far, length = self.pair
            desc['pulse_wave_velocity_probes'] = {
                'near': near, 'far': far, 'path_length': length,
                'method': 'foot to foot, feet by intersecting tangents'}
        return desc

    def publish(self, beats: Sequence[BeatVitals], sink: Sink, stamp_ns: Callable[[float], int],
                clock_offset: float = 0.0) -> None:
        """Send ``beats`` (oldest first), each stamped ``stamp_ns(t_end + clock_offset)``.

        An implausible beat is withheld and counted (:meth:`diagnostic_values`).
        """
        for v in beats:
            if not self._plausible(v):
                continue
            t_ns = stamp_ns(v.t_end + clock_offset)
            values = {'systolic': v.systolic, 'diastolic': v.diastolic, 'mean': v.mean}
            for kind, channels in self.pressure.items():
                for name, channel in channels.items():
                    sink.send(channel, cdr.fluid_pressure(values[kind][name], t_ns, name), t_ns)
            for key, channel in self.scalars.items():
                value = (v.pwv if key == PWV else v.heart.get(key) if key in HEART_COLUMNS
                         else getattr(v, key))
                if value is not None:
                    sink.send(channel, cdr.float64(float(value)), t_ns)

    def _plausible(self, v: BeatVitals) -> bool:
        """False, counted, when beat ``v`` has a value outside a plausibility band."""
        problems = beat_problems(v)
        with self._lock:
            self.last_beat_implausible = bool(problems)
            if problems:
                self.implausible += 1
                self.last_problem = '; '.join(problems)
        return not problems

    def diagnostic_values(self) -> dict[str, Any]:
        """Counters for ``/diagnostics``: beats withheld and the last one's problem."""
        with self._lock:
            return {'implausible_beats': self.implausible,
                    'last_implausible_beat': self.last_problem or 'none',
                    'last_beat_implausible': self.last_beat_implausible}
