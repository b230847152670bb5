"""hemo_node's parameters: one table of defaults, ranges, descriptions and checks.

Every parameter of the node is a row of :data:`PARAMETERS`. The same row gives

* the ``ParameterDescriptor`` it is declared with (description, ``FloatingPointRange`` or
  ``IntegerRange``, ``read_only`` for start-up parameters), readable through
  ``rcl_interfaces/srv/DescribeParameters``;
* the check applied at start-up and on every set (:func:`check_value`): the range, any rule
  the range cannot express, and for the live scales the solver's own rule
  (:func:`~hemo_ros.oned.simulation.require_positive`), so a value the solver would refuse
  is refused before it is accepted;
* the refusal messages of the parameter table of ``docs/node.md`` (checked by
  ``test/ros/test_parameters.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Callable, Optional

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from hemo_ros.io.messages import MAX_INLET_FLOW
from hemo_ros.oned.simulation import require_positive

#: Why ``flow_scale`` is refused on a case with a heart (its inflow is the heart's output).
NO_INFLOW = ('flow_scale scales a prescribed inflow; this case has a heart, whose output '
             'follows from the circulation. Fix: act on the heart with scenario/action, e.g. '
             '{"contractility": 0.6} for a weaker heart, or on the blood volume with '
             '{"hemorrhage": ...} or {"infusion": ...} (docs/scenarios.md)')


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of hemo_node.

    Attributes
    ----------
    name, default : str, Any
        Parameter name and default (its type is the parameter's type).
    description : str
        What it does (the descriptor's ``description`` and the docs' "accepted" column).
    reason : str
        Why a bad value is refused (``SetParametersResult.reason``, start-up error); '' when
        any value of the type is accepted.
    lo, hi : float or int, optional
        Closed range of the descriptor (``FloatingPointRange``/``IntegerRange``).
    extra : callable(value) -> bool, optional
        A rule the range cannot express (e.g. 0 or at least 1e-6).
    live : bool
        Settable while running; otherwise read-only after start.
    solver_rule : callable(name, value), optional
        The solver's own check of the value (raises ValueError).
    unused_on : callable(case) -> str, optional
        Why a value other than the default does nothing on this case, and what to use
        instead ('' when the parameter acts on it).
    """

    name: str
    default: Any
    description: str
    reason: str = ''
    lo: Optional[float] = None
    hi: Optional[float] = None
    extra: Optional[Callable[[Any], bool]] = None
    live: bool = False
    solver_rule: Optional[Callable[[str, float], None]] = None
    unused_on: Optional[Callable[[Any], str]] = None

    def descriptor(self) -> ParameterDescriptor:
        """A new descriptor for this parameter (never shared: rclpy stores and mutates it)."""
        d = ParameterDescriptor(name=self.name, description=self.description,
                                read_only=not self.live)
        if self.lo is not None and isinstance(self.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(self.lo),
                                                         to_value=float(self.hi), step=0.0)]
        elif self.lo is not None:
            d.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi),
                                            step=0)]
        return d


def _spec(name: str, default: Any, description: str, reason: str = '',
          lo: Optional[float] = None, hi: Optional[float] = None, **kw: Any) -> ParamSpec:
    return ParamSpec(name, default, description, reason, lo, hi, **kw)


_BIG = 1e12   # upper end of the ranges documented as ">= 0" (the descriptor needs one)

PARAMETERS: tuple[ParamSpec, ...] = (
    _spec('case', '', 'case file path, or a name found in the installed or source '
          "config/cases/ ('': config/cases/adult_live.yaml, the resting adult)"),
    _spec('scenario', '', "scenario file path, or a name in config/scenarios/ (''; none); "
          'its waveform files are read from its own folder only'),
    _spec('dt', 0.0, 'time step [s]; 0: the case solver.dt',
          'dt must be 0 (case value) or in [1e-6, 1e-2] s', 0.0, 1e-2,
          extra=lambda v: v == 0.0 or v >= 1e-6),
    _spec('publish_rate_hz', 50.0, 'probe (and /clock) publish rate [Hz], rounded to whole '
          'steps', 'publish_rate_hz must be in (0, 1000] Hz', 0.0, 1000.0,
          extra=lambda v: v > 0.0),
    _spec('segment_rate_hz', 0.0, 'segment arrays rate [Hz]; 0: automatic (all segment '
          'arrays together under 2000 msg/s)',
          'segment_rate_hz must be in [0, 1000] Hz (0: automatic)', 0.0, 1000.0),
    _spec('realtime', True, 'true paces to the wall clock; false runs as fast as possible '
          'and publishes /clock'),
    _spec('rate_factor', 1.0, 'simulated s per wall s', 'rate_factor must be in [0.01, 100]',
          0.01, 100.0),
    _spec('max_sim_time', 0.0, 'simulated s after going live, then the solver stops (log: '
          "'reached max_sim_time', /diagnostics finished=True) and the node stays up until "
          'SIGINT/SIGTERM; 0: run until stopped',
          'max_sim_time must be >= 0 s (0: run forever)', 0.0, _BIG),
    _spec('start_delay_s', 0.0, 'wall s to wait before the first step (for subscribers)',
          'start_delay_s must be in [0, 600] s', 0.0, 600.0),
    _spec('mcap_path', '', "MCAP log file ('': no log); checked at start: a new or regular "
          'file (not a folder, device or symbolic link) in a writable folder'),
    _spec('mcap_chunk_interval_s', 1.0, 'a chunk is closed and flushed at least this often '
          '[s], so a hard kill loses at most this much',
          'mcap_chunk_interval_s must be in (0, 10] s', 0.0, 10.0, extra=lambda v: v > 0.0),
    _spec('mcap_max_duration_s', 0.0, 'split into <stem>_0.mcap, <stem>_1.mcap, ... every '
          'this much log time [s]; 0: one file',
          'mcap_max_duration_s must be >= 0 s (0: one file)', 0.0, _BIG),
    _spec('mcap_max_size_mb', 0.0, 'split when a file reaches this size [MB]; 0: one file',
          'mcap_max_size_mb must be >= 0 MB (0: one file)', 0.0, _BIG),
    _spec('foxglove_port', 0, 'TCP port of the Foxglove WebSocket server; 0: off',
          'foxglove_port must be in [0, 65535] (0: off)', 0, 65535),
    _spec('foxglove_host', '127.0.0.1', 'address the Foxglove server listens on (0.0.0.0: '
          'every interface)'),
    _spec('probes', '', "comma-separated probe names to publish ('': all probes of the case)"),
    _spec('qos_depth', 10, 'history depth of the publishers and subscriptions',
          'qos_depth must be in [1, 1000]', 1, 1000),
    _spec('solver_nice', 0, 'nice value of the solver thread (below 0 needs root or '
          'CAP_SYS_NICE; refused: a warning); 0: unchanged',
          'solver_nice must be in [-20, 19] (0: unchanged)', -20, 19),
    _spec('pacing_lead_s', 0.02, 'steps run back to back until this far ahead of the wall '
          'clock [s], then sleep until half as far ahead; 0: sleep after every step',
          'pacing_lead_s must be in [0, 1] s (0: sleep after every step)', 0.0, 1.0),
    _spec('publish_wall_stress', False, 'true adds segments/<name>/hoop_stress (1D models)'),
    _spec('bedside_monitor', True, 'true publishes monitor/ecg, monitor/abp, monitor/pleth '
          '(one message per sample) and the per-beat pulse arrival and transit times, on a '
          'case with a radial probe and outlet'),
    _spec('settle', True, 'true runs the case to its periodic state before publishing; false '
          'starts from rest'),
    _spec('heart_rate_scale', 1.0, 'heart rate x this, from the next beat',
          'heart_rate_scale must be in [0.25, 4]', 0.25, 4.0, live=True,
          solver_rule=require_positive),
    _spec('flow_scale', 1.0, 'inlet flow x this, from the next beat (a case with a '
          'prescribed inflow)', 'flow_scale must be in [0.1, 5]', 0.1, 5.0, live=True,
          solver_rule=require_positive, unused_on=lambda case: '' if case.inlets else NO_INFLOW),
    _spec('resistance_scale', 1.0, 'every outlet resistance x this, from the next beat',
          'resistance_scale must be in [0.1, 10]', 0.1, 10.0, live=True,
          solver_rule=require_positive),
    _spec('inlet_timeout_s', 0.5, 'wall s without an inlet/flow sample before the waveform '
          'is used again', 'inlet_timeout_s must be in [0.01, 60] s', 0.01, 60.0, live=True),
    _spec('max_inlet_flow', MAX_INLET_FLOW, '|q| above this on inlet/* is rejected [m^3/s]',
          'max_inlet_flow must be in (0, 1e-2] m^3/s', 0.0, 1e-2, live=True,
          extra=lambda v: v > 0.0),
)
SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}
SCALES = {'heart_rate_scale': 'heart_rate', 'flow_scale': 'flow',
          'resistance_scale': 'resistance'}


def declare(node: Any, name: str) -> Any:
    """Declare parameter ``name`` of the table on ``node``; its value.

    Raises
    ------
    ValueError
        If the value given at start-up is refused (:func:`check_value`), with the reason.
    """
    from rclpy.exceptions import InvalidParameterValueException
    spec = SPECS[name]
    try:
        value = node.declare_parameter(name, spec.default, spec.descriptor()).value
    except InvalidParameterValueException as exc:
        given = getattr(node, '_parameter_overrides', {}).get(name)
        shown = repr(given.value) if given is not None else f'({exc})'
        raise ValueError(f'{spec.reason}; got {shown}') from None
    problem = check_value(name, value)
    if problem:
        raise ValueError(problem)
    return value


def check_value(name: str, value: Any, case: Optional[Any] = None) -> str:
    """'' if ``value`` is acceptable for parameter ``name``, else the reason it is refused.

    Numbers must be finite and in the row's range, pass its extra rule, and pass the
    solver's own rule for the live scales (the same function the model's setter calls).
    Given the node's ``case``, a value other than the default is also refused where the
    parameter would do nothing on it (``flow_scale`` on a case with a heart).
    """
    spec = SPECS.get(name)
    if spec is None or not spec.reason:
        return ''
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not spec.lo <= value <= spec.hi \
            or (spec.extra is not None and not spec.extra(value)):
        return f'{spec.reason}; got {value!r}'
    if spec.solver_rule is not None:
        try:
            spec.solver_rule(name, float(value))
        except ValueError as exc:
            return f'{spec.reason}; got {value!r} (solver: {exc})'
    if case is not None and spec.unused_on is not None and value != spec.default:
        unused = spec.unused_on(case)
        if unused:
            return f'{unused}; got {name} = {value!r}'
    return ''

