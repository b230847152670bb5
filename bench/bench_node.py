"""Benchmark of hemo_node on a case (default: config/cases/default.yaml).

Prints:
1. offline: the solver's compute per simulated second (CPU time of this process stepping the
   case, no ROS);
2. the node over ``--seconds`` of its run, between two ``/diagnostics`` reports: compute per
   simulated second as the CPU time of the whole node process (every thread: solver, DDS,
   executor; from /proc/PID/stat, so other load on the machine inflates it less than wall
   time), the node's own busy wall time per simulated second (``compute_s_per_sim_s`` of
   /diagnostics), the real-time factor, and the share of steps finished after their deadline,
   with the load average (a real-time factor is only as good as the CPU the machine gives),
   and the CPU per simulated second of the node's three busiest threads;
3. every segment's pressure and flow topic and every probe topic: messages received per topic
   by one Python subscriber (fewest, most, expected from the configured rates);
4. the publish rate achieved on a probe topic and its jitter, and the latency from an
   ``inlet/flow`` message to the first ``segments/<inlet>/flow`` array carrying that flow.

Run: ``.venv/bin/python bench/bench_node.py [--case PATH] [--seconds S]``; the node's ADAN56
target is measured with ``--case config/cases/adan56_live.yaml --seconds 40``, the axisymmetric
carotid at its default mesh with ``--case config/cases/common_carotid.yaml --axisymmetric cca``.
"""
import argparse
import dataclasses
import os
from pathlib import Path
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test')]

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure, JointState  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.case.dump import dump_case  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.ros.node import resolve_case, topic_token  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values  # noqa: E402


def cpu_model():
    """CPU model name and count (lscpu's 'Model name')."""
    for line in Path('/proc/cpuinfo').read_text().splitlines():
        if line.startswith('model name'):
            return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} CPUs"
    return f'{os.cpu_count()} CPUs'


def offline_headroom(case_path, sim_seconds=1.0):
    """CPU seconds per simulated second of stepping the case in this process (no ROS)."""
    sim = build_model(load_case(case_path))
    sim.step()                                   # first step: imports, caches
    n = max(1, round(sim_seconds / sim.dt))
    t0 = time.process_time()
    for _ in range(n):
        sim.step()
    return (time.process_time() - t0) / (n * sim.dt), sim


def process_cpu_s(pid):
    """User + system CPU time of process ``pid`` so far, all threads [s] (/proc/PID/stat).

    ``pid`` may also be ``'PID/task/TID'``: that one thread's.
    """
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def thread_cpu_s(pid):
    """{thread id: user + system CPU time so far [s]} of the threads of process ``pid``."""
    out = {}
    for task in Path(f'/proc/{pid}/task').iterdir():
        try:
            out[task.name] = process_cpu_s(f'{pid}/task/{task.name}')
        except OSError:                 # the thread ended meanwhile
            continue
    return out


def diagnostics_snapshot(listener, pid):
    """Wait for the next /diagnostics report; (receive time, its values, node CPU s then).

    The CPU is a pair: the whole process [s] and {thread id: [s]}.
    """
    n0 = len(listener.messages('/diagnostics'))
    listener.wait_for(lambda: len(listener.messages('/diagnostics')) > n0, 5,
                      'a /diagnostics report')
    cpu = (process_cpu_s(pid), thread_cpu_s(pid))
    t_rx, msg = listener.messages('/diagnostics')[-1]
    return t_rx, diagnostics_values(msg), cpu


def node_figures(first, last):
    """Figures of the node between two diagnostics snapshots."""
    (t0, d0, (c0, k0)), (t1, d1, (c1, k1)) = first, last
    sim = float(d1['sim_time']) - float(d0['sim_time'])
    threads = sorted((k1[k] - k0.get(k, 0.0) for k in k1), reverse=True)
    steps = int(d1['steps']) - int(d0['steps'])
    late = int(d1['step_overruns']) - int(d0['step_overruns'])
    return {'sim_s': sim, 'wall_s': t1 - t0, 'rtf': sim / (t1 - t0),
            'cpu_per_sim_s': (c1 - c0) / max(sim, 1e-12), 'steps': steps, 'late': late,
            'late_pct': 100.0 * late / max(steps, 1),
            'busy_per_sim_s': float(d1['compute_s_per_sim_s']),
            'threads_per_sim_s': [c / max(sim, 1e-12) for c in threads[:3]],
            'resyncs': int(d1['schedule_resyncs']) - int(d0['schedule_resyncs'])}


def measure_node(case_path, seconds, sim, mcap='', nice=0, monitor=True):
    listener = Listener('hemo_bench')
    heart = getattr(sim, 'circuit', None) is not None      # a heart: no inlet to stream
    inlet_seg = (sim.case.inlets[0].vessel if hasattr(sim, 'case') and not heart
                 else sim.segment_names[0])
    flow_topic = f'segments/{topic_token(inlet_seg)}/flow'
    all_topics = [f'segments/{topic_token(n)}/{q}' for n in sim.segment_names
                  for q in ('pressure', 'flow')]
    probe_topics = [f'probes/{topic_token(p)}/pressure' for p in sim.probe_names]
    for topic in all_topics:
        listener.subscribe(topic, Float64MultiArray, qos.sensor_qos(100))
    for topic in probe_topics:
        listener.subscribe(topic, FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(Float64, 'inlet/flow', qos.reliable_qos())
    log = Path(os.environ.get('TMPDIR', '/tmp')) / f'bench_node_{os.getpid()}.log'
    params = {'case': str(case_path), 'solver_nice': nice, 'bedside_monitor': monitor}
    if monitor:                     # the bedside monitor's topics, where the case has them
        listener.subscribe('monitor/ecg', JointState, qos.sensor_qos(1000))
        listener.subscribe('monitor/abp', FluidPressure, qos.sensor_qos(1000))
    node = NodeProcess({**params, **({'mcap_path': mcap} if mcap else {})}, log)
    try:
        listener.wait_for(lambda: len(listener.messages(probe_topics[0])) > 50, 60,
                          'the node to publish')
        load0 = os.getloadavg()[0]
        first = diagnostics_snapshot(listener, node.proc.pid)
        t_start = time.monotonic()
        monitor_topics = ['monitor/ecg', 'monitor/abp'] if monitor else []
        counts0 = {t: len(listener.messages(t))
                   for t in all_topics + probe_topics + monitor_topics}
        time.sleep(max(0.0, seconds - 1.0))
        last = diagnostics_snapshot(listener, node.proc.pid)
        elapsed = time.monotonic() - t_start
        counts = {t: len(listener.messages(t)) - counts0[t] for t in counts0}
        rx = np.array([t for t, _ in listener.messages(probe_topics[0])
                       if t >= t_start])
        figures = node_figures(first, last)
        figures['load'] = (load0, os.getloadavg()[0])
        latencies = np.zeros(0) if heart else inlet_latency(listener, pub, flow_topic)
        diag = last[1]
    finally:
        node.stop()
        listener.close()
    return elapsed, counts, rx, latencies, diag, figures


def inlet_latency(listener, pub, flow_topic, repeats=20):
    """Seconds from publishing inlet/flow to the first array whose node 0 equals it."""
    listener.wait_for(lambda: pub.get_subscription_count() > 0, 10, 'inlet/flow subscription')
    out = []
    for k in range(repeats):
        value = (1.0 + 0.5 * (k % 2)) * 1.0e-4 + k * 1e-7
        n0 = len(listener.messages(flow_topic))
        t_send = time.monotonic()
        pub.publish(Float64(data=value))
        end = t_send + 2.0
        found = None
        while found is None and time.monotonic() < end:
            for t, msg in listener.messages(flow_topic)[n0:]:
                if abs(msg.data[0] - value) <= 1e-12 * value:
                    found = t - t_send
                    break
            time.sleep(0.001)
        out.append(np.nan if found is None else found)
        time.sleep(0.2)            # < inlet_timeout_s: the stream stays in use
    return np.array(out)


def axisymmetric_variant(case_path, vessels):
    """A copy of the case with ``vessels`` on the axisymmetric model, in the temp folder."""
    case = load_case(case_path)
    unknown = set(vessels) - {v.name for v in case.vessels}
    if unknown:
        raise SystemExit(f'--axisymmetric: {sorted(unknown)} not in {case_path.name}')
    case = dataclasses.replace(case, vessels=tuple(
        dataclasses.replace(v, model='axisymmetric') if v.name in vessels else v
        for v in case.vessels))
    tmp = Path(os.environ.get('TMPDIR', '/tmp'))
    out = tmp / f'{case_path.stem}_axisymmetric_{os.getpid()}.yaml'
    dump_case(case, out)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--case', default='', help='case file (default: the shipped default)')
    parser.add_argument('--seconds', type=float, default=10.0, help='measuring time [s]')
    parser.add_argument('--nice', type=int, default=0,
                        help='solver_nice of the node (e.g. -10; below 0 needs root)')
    parser.add_argument('--mcap', default='', help='also log to this MCAP file (mcap_path)')
    parser.add_argument('--no-monitor', action='store_true',
                        help='bedside_monitor:=false (no ECG, arterial line and PPG topics)')
    parser.add_argument('--markdown', help='write the table into this page (docs/benchmarks.md)')
    parser.add_argument('--axisymmetric', nargs='+', default=(), metavar='VESSEL',
                        help='run these vessels with the axisymmetric model (the coupled model '
                             'at the default mesh, e.g. the carotid: --case '
                             'config/cases/common_carotid.yaml --axisymmetric cca)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    case_path = resolve_case(args.case)
    if args.axisymmetric:
        case_path = axisymmetric_variant(case_path, args.axisymmetric)
    per_sim_s, sim = offline_headroom(case_path)
    print(f'case {case_path.name}: {len(sim.segment_names)} segments, dt = {sim.dt:g} s '
          f'({sim.case.solver.time_scheme}); {cpu_model()}')
    print(f'offline solver: {per_sim_s:.3f} s CPU per simulated s '
          f'(headroom x{1 / per_sim_s:.2f} over real time)')
    elapsed, counts, rx, lat, diag, fig = measure_node(case_path, args.seconds, sim, args.mcap,
                                                       args.nice, not args.no_monitor)
    print(f"node{' logging MCAP' if args.mcap else ''} (solver_nice {args.nice}) over "
          f"{fig['wall_s']:.1f} s wall "
          f"({fig['sim_s']:.1f} s simulated), load average "
          f"{fig['load'][0]:.2f} -> {fig['load'][1]:.2f} on {os.cpu_count()} CPUs:")
    print(f"  compute per simulated s: {fig['cpu_per_sim_s']:.3f} s CPU (whole node process); "
          f"busy wall time {fig['busy_per_sim_s']:.3f} s (/diagnostics, last second)")
    print('  busiest threads (the solver thread first, then the executor and DDS): '
          + ', '.join(f'{c:.3f}' for c in fig['threads_per_sim_s']) + ' s CPU per simulated s')
    print(f"  real-time factor {fig['rtf']:.3f}; late steps {fig['late']} of {fig['steps']} "
          f"({fig['late_pct']:.2f} %), schedule resyncs {fig['resyncs']}; Newton iterations "
          f"mean {float(diag['newton_iterations_mean']):.2f}")
    seg = [counts[t] for t in counts if t.startswith('segments/')]
    prb = [counts[t] for t in counts if t.startswith('probes/')]
    seg_hz, pub_hz = float(diag['segment_rate_hz']), float(diag['publish_rate_hz'])
    print(f'  {len(seg)} segment topics (pressure and flow of {len(seg) // 2} segments): '
          f'{sum(c > 0 for c in seg)} publishing, {min(seg)}-{max(seg)} messages each '
          f'(configured {seg_hz:g} Hz x {elapsed:.1f} s = {seg_hz * elapsed:.0f})')
    print(f'  {len(prb)} probe topics: {sum(c > 0 for c in prb)} publishing, '
          f'{min(prb)}-{max(prb)} messages each (configured {pub_hz:g} Hz = '
          f'{pub_hz * elapsed:.0f})')
    for topic in ('monitor/ecg', 'monitor/abp'):
        if topic in counts:
            print(f'  {topic}: {counts[topic] / elapsed:.1f} messages/s received')
    dts = np.diff(rx)
    print(f"probe topic: {len(rx) / elapsed:.2f} Hz received (configured "
          f"{float(diag['publish_rate_hz']):g} Hz); interval mean {1e3 * dts.mean():.2f} ms, "
          f"std {1e3 * dts.std():.2f} ms, min {1e3 * dts.min():.2f} ms, "
          f"max {1e3 * dts.max():.2f} ms")
    total = sum(counts.values()) / elapsed
    print(f'all {len(counts)} output topics: {total:.0f} msg/s received by one Python listener '
          f'(capacity ~4000 msg/s: {"keeps up" if total < 4000 else "saturated"})')
    ok = lat[np.isfinite(lat)]
    if ok.size:
        print(f'inlet/flow -> output latency over {lat.size} samples: median '
              f'{1e3 * np.median(ok):.1f} ms, p90 {1e3 * np.percentile(ok, 90):.1f} ms, '
              f'max {1e3 * ok.max():.1f} ms, missed {int(np.sum(~np.isfinite(lat)))}')
    elif lat.size:
        print('inlet/flow -> output latency: no output reflected the input within 2 s')
    if args.markdown:
        from tables import write_section
        latency = (f'median {1e3 * np.median(ok):.1f} ms, p90 {1e3 * np.percentile(ok, 90):.1f} '
                   f'ms, max {1e3 * ok.max():.1f} ms' if ok.size else
                   'no output within 2 s' if lat.size else '- (a heart: no inlet)')
        rows = [('case', f'{case_path.name}, {len(sim.segment_names)} segments, dt {sim.dt:g} s'),
                ('offline solver, CPU per simulated s', f'{per_sim_s:.3f} s'),
                ('node process, CPU per simulated s', f"{fig['cpu_per_sim_s']:.3f} s"),
                ('node, busy wall time per simulated s', f"{fig['busy_per_sim_s']:.3f} s"),
                ('node, real-time factor', f"{fig['rtf']:.3f} (load average "
                                           f"{fig['load'][0]:.1f})"),
                ('steps after their deadline', f"{fig['late']} of {fig['steps']} "
                                               f"({fig['late_pct']:.2f} %)"),
                ('segment and probe topics publishing', f'{sum(c > 0 for c in counts.values())} '
                                                        f'of {len(counts)}'),
                ('probe topic rate', f'{len(rx) / elapsed:.2f} Hz (interval std '
                                     f'{1e3 * dts.std():.1f} ms, max {1e3 * dts.max():.0f} ms)'),
                ('all output topics, one Python listener', f'{total:.0f} msg/s'),
                ('inlet/flow -> output latency', latency)]
        key = 'bench_node' if not args.case else f'bench_node_{case_path.stem}'
        write_section(args.markdown, key, f'ROS node, {case_path.stem}',
                      f'bench/bench_node.py --seconds {args.seconds:g}'
                      + (f' --case {args.case}' if args.case else '')
                      + (f' --nice {args.nice}' if args.nice else ''), ('quantity', 'measured'),
                      rows)


if __name__ == '__main__':
    main()
