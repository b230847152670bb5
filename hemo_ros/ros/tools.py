"""Command-line tools standing in for ros2cli and rosbag2 (neither installs from PyPI).

- ``hemo-replay FILE.mcap [--rate R] [--loop] [--clock]``: republish an MCAP on its recorded
  schedule, with the recorded QoS, as raw CDR (so subscribers get the recorded bytes);
- ``hemo-echo TOPIC [--once] [-n N]``: print messages as YAML documents;
  ``hemo-echo FILE.mcap [--topic T] [-n N]`` prints a log's messages (closed or not);
- ``hemo-topics``: list topics and types once discovery has settled (the graph unchanged for
  ``--settle`` s, at most ``--wait`` s);
- ``hemo-hz TOPIC [--window S]``: receive rate, interval min/max/std over a sliding window.

Each is also reachable as ``python -m hemo_ros.ros.tools {replay,echo,topics,hz} ...``.
"""
from __future__ import annotations

import argparse
import array
import math
import sys
import time
from typing import Any, Optional, Sequence

import numpy as np
import rclpy
from rclpy.exceptions import NameValidationException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
import yaml

from hemo_ros.io.export import same_topic
from hemo_ros.io.mcap_log import split_type_name
from hemo_ros.io.mcap_recover import read_mcap
from hemo_ros.ros.messages import message_class
from hemo_ros.ros.qos import profile_from_yaml

# Discovery is over once the graph has not changed for GRAPH_SETTLE_S [s] after something
# was found, or FIRST_CONTACT_S [s] if nothing was: here another process's endpoints arrived
# 0.6-1.5 s after a tool started (all of a participant's endpoints at once) on a quiet
# machine, but more than 3 s once during the whole test suite (load average ~4 on 2 cores;
# Fast DDS re-announces a participant every 3 s after its first few announcements).
GRAPH_SETTLE_S = 1.0
FIRST_CONTACT_S = 5.0
TOPIC_SETTLE_S = 0.5     # the publishers of one topic, once it is found [s]


def _run(main_fn: Any, argv: Optional[Sequence[str]], prog: str) -> int:
    """Run a tool inside rclpy init/shutdown (the Jazzy demos' pattern); returns the exit code.

    Bad input (an invalid topic name, a missing or unreadable file) is a message on stderr
    and exit status 1, never a traceback.
    """
    args = rclpy.utilities.remove_ros_args(list(sys.argv if argv is None else ['x', *argv]))
    rclpy.init(args=None if argv is None else ['x', *argv])
    node = None
    try:
        node, code = main_fn(args[1:])
        return code
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except (ValueError, OSError, NameValidationException) as exc:
        print(f'{prog}: {exc}', file=sys.stderr)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def _spin_until(node: Node, done: Any, timeout: Optional[float]) -> bool:
    """Spin ``node`` until ``done()`` or ``timeout`` seconds; returns done()."""
    end = None if timeout is None else time.monotonic() + timeout
    while rclpy.ok() and not done():
        if end is not None and time.monotonic() >= end:
            break
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(done())


def graph_snapshot(node: Node) -> tuple:
    """Topics with their types and the nodes seen: what discovery has found so far."""
    topics = tuple(sorted((name, tuple(types))
                          for name, types in node.get_topic_names_and_types()))
    return topics, tuple(sorted(node.get_node_names_and_namespaces()))


def wait_for_graph(node: Node, settle: float, timeout: float,
                   snapshot: Any = graph_snapshot, first_contact: float = 0.0) -> float:
    """Spin until ``snapshot(node)`` has not changed for ``settle`` seconds; the time waited.

    Discovery of other processes' nodes and endpoints takes from a fraction of a second to a
    few seconds, so a fixed wait lists too little on a slow discovery and wastes time on a
    fast one. While nothing has changed since the start, the wait is ``first_contact`` [s]
    instead (the first remote participant may take that long to answer); the whole wait is
    bounded by ``timeout`` [s].
    """
    t0 = time.monotonic()
    first = last = snapshot(node)
    since = t0
    while rclpy.ok():
        now = time.monotonic()
        needed = max(settle, first_contact) if last == first else settle
        if now - since >= needed or now - t0 >= timeout:
            break
        rclpy.spin_once(node, timeout_sec=0.05)
        current = snapshot(node)
        if current != last:
            last, since = current, time.monotonic()
    return time.monotonic() - t0


def checked_topic(node: Node, topic: str) -> str:
    """``topic`` resolved for ``node``; ValueError naming the fix if it is not a valid name."""
    from rclpy.validate_full_topic_name import validate_full_topic_name
    try:
        full = node.resolve_topic_name(topic)
        validate_full_topic_name(full)
    except (NameValidationException, RuntimeError) as exc:     # RCLError is a RuntimeError
        raise ValueError(f'{topic!r} is not a valid ROS topic name ({exc}). Fix: give a '
                         'name such as /probes/aorta_mid/pressure (see hemo-topics)') from None
    return full


def wait_for_topic(node: Node, topic: str, timeout: float) -> Optional[str]:
    """Type name of ``topic`` once discovered (None after ``timeout`` seconds)."""
    name = node.resolve_topic_name(topic)
    found: list[str] = []

    def done() -> bool:
        for t, types in node.get_topic_names_and_types():
            if t == name and types:
                found.append(types[0])
                return True
        return False
    t0 = time.monotonic()
    _spin_until(node, done, timeout)
    if found:   # let every publisher of the topic be discovered before choosing the QoS
        name = node.resolve_topic_name(topic)
        wait_for_graph(node, TOPIC_SETTLE_S, max(timeout - (time.monotonic() - t0), 0.0),
                       lambda n: sorted(str(i.qos_profile) + i.node_name
                                        for i in n.get_publishers_info_by_topic(name)))
    return found[0] if found else None


def adapted_qos(node: Node, topic: str, depth: int = 100) -> QoSProfile:
    """Subscription QoS compatible with every current publisher of ``topic``.

    Reliable only if all publishers are reliable; transient local only if all are (so a
    latched ``network`` is received), as ``ros2 topic echo`` adapts its QoS.
    """
    infos = node.get_publishers_info_by_topic(node.resolve_topic_name(topic))
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def message_to_dict(msg: Any) -> Any:
    """Plain Python structure of a ROS message (arrays as lists) for printing or JSON."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: message_to_dict(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array, np.ndarray)):
        return [message_to_dict(v) for v in msg]
    if isinstance(msg, bytes):
        return list(msg)
    if isinstance(msg, (np.floating, np.integer)):
        return msg.item()
    return msg


# ---- hemo-topics ------------------------------------------------------------------------
def _topics(argv: list[str]) -> tuple[Node, int]:
    parser = argparse.ArgumentParser(prog='hemo-topics', description='List topics and types.')
    parser.add_argument('--wait', type=float, default=10.0,
                        help='longest discovery time before listing [s] (default 10)')
    parser.add_argument('--settle', type=float, default=GRAPH_SETTLE_S,
                        help='list once the graph has not changed for this long [s] '
                             f'(default {GRAPH_SETTLE_S:g})')
    parser.add_argument('--first-contact', type=float, default=FIRST_CONTACT_S,
                        help='wait this long if no other node shows up [s] '
                             f'(default {FIRST_CONTACT_S:g})')
    parser.add_argument('-t', '--show-types', action='store_true', help='print the types')
    args = parser.parse_args(argv)
    node = rclpy.create_node('hemo_topics')
    wait_for_graph(node, args.settle, args.wait, first_contact=args.first_contact)
    for name, types in sorted(node.get_topic_names_and_types()):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return node, 0


# ---- hemo-echo --------------------------------------------------------------------------
def _echo(argv: list[str]) -> tuple[Node, int]:
    parser = argparse.ArgumentParser(prog='hemo-echo', description='Print messages of a topic.')
    parser.add_argument('topic')
    parser.add_argument('--once', action='store_true', help='print one message and exit')
    parser.add_argument('-n', type=int, default=0, help='exit after N messages (0: run on)')
    parser.add_argument('--timeout', type=float, default=None,
                        help='give up after this many seconds [s]')
    parser.add_argument('--wait', type=float, default=10.0,
                        help='time to wait for the topic to appear [s]')
    args = parser.parse_args(argv)
    limit = 1 if args.once else args.n
    node = rclpy.create_node('hemo_echo')
    checked_topic(node, args.topic)
    type_name = wait_for_topic(node, args.topic, args.wait)
    if type_name is None:
        print(f'hemo-echo: topic {args.topic!r} not found within {args.wait:g} s; '
              'check the name with hemo-topics', file=sys.stderr)
        return node, 1
    count = [0]

    def callback(msg: Any) -> None:
        if limit and count[0] >= limit:
            return
        count[0] += 1
        print(yaml.safe_dump(message_to_dict(msg), sort_keys=False, width=1000), end='')
        print('---', flush=True)
    node.create_subscription(message_class(type_name), args.topic, callback,
                             adapted_qos(node, args.topic))
    _spin_until(node, lambda: bool(limit) and count[0] >= limit, args.timeout)
    return node, 0 if (not limit or count[0] >= limit) else 1


def echo_file(argv: Sequence[str]) -> int:
    """``hemo-echo FILE.mcap [--topic T] [-n N]``: print a log's messages as YAML documents.

    The file may be unclosed (writer killed): how many messages were recovered and where the
    file ends is said on stderr.
    """
    parser = argparse.ArgumentParser(prog='hemo-echo', description='Print messages of an MCAP.')
    parser.add_argument('file')
    parser.add_argument('--topic', action='append', default=None,
                        help='print only this topic (repeatable; a relative name matches it '
                             'in any namespace)')
    parser.add_argument('-n', type=int, default=0, help='stop after N messages (0: all)')
    args = parser.parse_args(list(argv))
    from rclpy.serialization import deserialize_message
    found = read_mcap(args.file)
    print(f'hemo-echo: {found.report()}', file=sys.stderr)
    count = 0
    for m in found.messages:
        ch = found.channels.get(m.channel_id)
        schema = found.schemas.get(ch.schema_id) if ch else None
        if schema is None or (args.topic and not any(same_topic(ch.topic, t)
                                                     for t in args.topic)):
            continue
        msg = deserialize_message(m.data, message_class(schema.name))
        print(f'# {ch.topic} at {m.log_time * 1e-9:.9f} s')
        print(yaml.safe_dump(message_to_dict(msg), sort_keys=False, width=1000), end='')
        print('---', flush=True)
        count += 1
        if args.n and count >= args.n:
            break
    if not count:
        have = sorted({ch.topic for ch in found.channels.values()})
        print(f'hemo-echo: no message to print in {args.file}'
              + (f' on {args.topic}' if args.topic else '') + f'; its topics: {have}',
              file=sys.stderr)
    return 0 if count else 1


# ---- hemo-hz ----------------------------------------------------------------------------
def rate_statistics(times: np.ndarray) -> dict[str, float]:
    """Rate and interval statistics of receive times [s]: rate [Hz], min/max/std interval [s]."""
    dts = np.diff(times)
    if dts.size == 0:
        return {'rate': math.nan, 'min': math.nan, 'max': math.nan, 'std': math.nan, 'n': 0}
    return {'rate': 1.0 / float(np.mean(dts)), 'min': float(dts.min()),
            'max': float(dts.max()), 'std': float(dts.std()), 'n': int(dts.size)}


def _hz(argv: list[str]) -> tuple[Node, int]:
    parser = argparse.ArgumentParser(prog='hemo-hz', description='Measure a topic\'s rate.')
    parser.add_argument('topic')
    parser.add_argument('--window', type=float, default=5.0,
                        help='sliding window of receive times [s] (default 5)')
    parser.add_argument('--duration', type=float, default=None,
                        help='exit after this many seconds [s] (default: run on)')
    parser.add_argument('--wait', type=float, default=10.0, help='topic discovery time [s]')
    args = parser.parse_args(argv)
    node = rclpy.create_node('hemo_hz')
    checked_topic(node, args.topic)
    type_name = wait_for_topic(node, args.topic, args.wait)
    if type_name is None:
        print(f'hemo-hz: topic {args.topic!r} not found within {args.wait:g} s',
              file=sys.stderr)
        return node, 1
    times: list[float] = []
    node.create_subscription(message_class(type_name), args.topic,
                             lambda _: times.append(time.monotonic()),
                             adapted_qos(node, args.topic), raw=True)
    end = None if args.duration is None else time.monotonic() + args.duration
    next_report = time.monotonic() + 1.0
    while rclpy.ok() and (end is None or time.monotonic() < end):
        rclpy.spin_once(node, timeout_sec=0.02)
        if time.monotonic() >= next_report:
            next_report += 1.0
            cut = time.monotonic() - args.window
            while times and times[0] < cut:
                times.pop(0)
            s = rate_statistics(np.array(times))
            print(f"average rate: {s['rate']:.3f} Hz  min: {s['min']:.4f} s  "
                  f"max: {s['max']:.4f} s  std dev: {s['std']:.5f} s  window: {s['n']}",
                  flush=True)
    return node, 0


# ---- hemo-replay ------------------------------------------------------------------------
def read_ros2_log(path: str) -> tuple[dict[int, tuple[str, str, str]],
                                      list[tuple[int, int, bytes]]]:
    """Channels {id: (topic, type, qos yaml)} and messages [(log_time_ns, channel, data)].

    An unclosed file (writer killed) is read up to its last complete record; what was
    recovered and where the file ends is said on stderr.
    """
    found = read_mcap(path)
    if not found.complete:
        print(f'hemo-replay: {found.report()}', file=sys.stderr)
    channels = {}
    for cid, ch in found.channels.items():
        schema = found.schemas.get(ch.schema_id)
        if ch.message_encoding != 'cdr' or schema is None or schema.encoding != 'ros2msg':
            continue
        channels[cid] = (ch.topic, schema.name, ch.metadata.get('offered_qos_profiles', ''))
    msgs = [(m.log_time, m.channel_id, m.data) for m in found.messages if m.channel_id in channels]
    return channels, msgs


def _replay(argv: list[str]) -> tuple[Node, int]:
    parser = argparse.ArgumentParser(prog='hemo-replay',
                                     description='Republish an MCAP on its recorded schedule.')
    parser.add_argument('file')
    parser.add_argument('--rate', type=float, default=1.0, help='speed factor (default 1)')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--clock', action='store_true',
                        help='publish /clock with the recorded log times')
    parser.add_argument('--delay', type=float, default=1.0,
                        help='wait this long after creating publishers, for discovery [s]')
    parser.add_argument('--wait-subscribers', action='store_true',
                        help='start as soon as some topic has a subscriber (at most --delay s)')
    parser.add_argument('--topics', nargs='*', default=None, help='replay only these topics')
    args = parser.parse_args(argv)
    if not args.rate > 0:
        parser.error('--rate must be > 0')
    channels, msgs = read_ros2_log(args.file)
    if args.topics is not None:
        channels = {c: v for c, v in channels.items()
                    if any(same_topic(v[0], t) for t in args.topics)}
        msgs = [m for m in msgs if m[1] in channels]
    node = rclpy.create_node('hemo_replay')
    pubs = {}
    for cid, (topic, type_name, qos_text) in channels.items():
        split_type_name(type_name)
        pubs[cid] = node.create_publisher(message_class(type_name), topic,
                                          profile_from_yaml(qos_text))
    has_clock = any(v[0] == '/clock' for v in channels.values())
    clock_pub = None
    if args.clock and not has_clock:
        from rosgraph_msgs.msg import Clock
        clock_pub = node.create_publisher(Clock, '/clock', 10)
    if args.wait_subscribers:
        _spin_until(node, lambda: any(p.get_subscription_count() for p in pubs.values()),
                    args.delay)
        _spin_until(node, lambda: False, 0.3)    # the other topics' subscribers, if any
    else:
        _spin_until(node, lambda: False, args.delay)
    if not msgs:
        print(f'hemo-replay: {args.file} has no ROS 2 messages', file=sys.stderr)
        return node, 1
    print(f'hemo-replay: {len(msgs)} messages on {len(channels)} topics, '
          f'{(msgs[-1][0] - msgs[0][0]) * 1e-9:.3f} s at rate {args.rate:g}', flush=True)
    while rclpy.ok():
        _play_once(node, msgs, pubs, clock_pub, args.rate)
        if not args.loop:
            break
    _spin_until(node, lambda: False, 0.5)   # let reliable messages drain
    return node, 0


def _play_once(node: Node, msgs: list, pubs: dict, clock_pub: Any, rate: float) -> None:
    from hemo_ros.ros.messages import stamp
    t0_log, t0_wall = msgs[0][0], time.monotonic()
    for log_time, cid, data in msgs:
        due = t0_wall + (log_time - t0_log) * 1e-9 / rate
        while (wait := due - time.monotonic()) > 0 and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=min(wait, 0.05))
        if not rclpy.ok():
            return
        if clock_pub is not None:
            from rosgraph_msgs.msg import Clock
            clock_pub.publish(Clock(clock=stamp(log_time)))
        pubs[cid].publish(data)


def topics_main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point ``hemo-topics``."""
    return _run(_topics, argv, 'hemo-topics')


def echo_main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point ``hemo-echo``: a topic, or an MCAP file (no ROS graph needed)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0].endswith('.mcap'):
        try:
            return echo_file(args)
        except (ValueError, OSError) as exc:
            print(f'hemo-echo: {exc}', file=sys.stderr)
            return 1
    return _run(_echo, argv, 'hemo-echo')


def hz_main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point ``hemo-hz``."""
    return _run(_hz, argv, 'hemo-hz')


def replay_main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point ``hemo-replay``."""
    return _run(_replay, argv, 'hemo-replay')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m hemo_ros.ros.tools {replay,echo,topics,hz} ...``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    tools = {'replay': replay_main, 'echo': echo_main, 'topics': topics_main, 'hz': hz_main}
    if not argv or argv[0] not in tools:
        print(f"usage: python -m hemo_ros.ros.tools {{{','.join(tools)}}} ...", file=sys.stderr)
        return 2
    return tools[argv[0]](argv[1:])


if __name__ == '__main__':
    sys.exit(main())
