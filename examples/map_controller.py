"""An example controller under test: a vasopressor-like PI loop on mean arterial pressure.

Subscribes to one probe's pressure of a hemo_node (``probes/<probe>/pressure``), averages it
over a window of one heart period, and every window sends ``{"resistance": factor}`` on
``scenario/action`` so that the mean pressure returns to ``target_pa``: factor = 1 + kp e +
ki int e dt (e = target - mean [Pa], t in simulated seconds), clamped to [min_factor,
max_factor]. Simulated time is read from the message stamps: give the node's ``rate_factor``
(stamps advance 1 / rate_factor s per simulated second in real time). It shows how a device
under test closes the loop through ROS; it is not a clinical algorithm.

Run: ``python -m examples.map_controller --ros-args -p target_pa:=12700.0 -r
__ns:=/bed1`` next to a node in the same namespace.
"""
from __future__ import annotations

import contextlib
import json
import sys
from typing import Optional

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure
from std_msgs.msg import String

from hemo_ros.ros import qos


class MapController(Node):
    """PI control of the beat-mean pressure at a probe through the outlet resistance."""

    def __init__(self) -> None:
        super().__init__('map_controller')
        for name, default in (('probe', 'aorta_mid'), ('target_pa', 12.7e3),
                              ('window_s', 1.1), ('kp', 5.0e-5), ('ki', 2.0e-5),
                              ('min_factor', 0.5), ('max_factor', 3.0), ('rate_factor', 1.0)):
            self.declare_parameter(name, default)
        p = {n: self.get_parameter(n).value for n in ('probe', 'target_pa', 'window_s', 'kp',
                                                       'ki', 'min_factor', 'max_factor',
                                                       'rate_factor')}
        if not (p['window_s'] > 0.0 and p['rate_factor'] > 0.0
                and p['min_factor'] < p['max_factor']):
            raise ValueError('window_s and rate_factor must be > 0 and min_factor < max_factor')
        self.p = p
        self._samples: list[tuple[float, float]] = []
        self._integral = 0.0
        self._window_start: Optional[float] = None
        self.factor = 1.0
        self._pub = self.create_publisher(String, 'scenario/action', qos.reliable_qos())
        self.create_subscription(FluidPressure, f'probes/{p["probe"]}/pressure', self._on_p,
                                 qos.sensor_qos(100))

    def _on_p(self, msg: FluidPressure) -> None:
        t = (msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec) * self.p['rate_factor']
        if self._window_start is None:
            self._window_start = t
        self._samples.append((t, msg.fluid_pressure))
        if t - self._window_start < self.p['window_s']:
            return
        mean = sum(v for _, v in self._samples) / len(self._samples)
        dt = t - self._window_start
        self._samples, self._window_start = [], t
        error = self.p['target_pa'] - mean
        self._integral += error * dt
        raw = 1.0 + self.p['kp'] * error + self.p['ki'] * self._integral
        self.factor = min(max(raw, self.p['min_factor']), self.p['max_factor'])
        if raw != self.factor:                     # anti-windup: undo this window's integral
            self._integral -= error * dt
        self._pub.publish(String(data=json.dumps({'resistance': round(self.factor, 6)})))
        self.get_logger().info(f'mean {mean:.0f} Pa, target {self.p["target_pa"]:.0f} Pa: '
                               f'resistance x{self.factor:.4f}')


def main(args: Optional[list[str]] = None) -> int:
    """Entry point; exit code 1 for invalid parameters."""
    rclpy.init(args=args)
    try:
        node = MapController()
    except ValueError as exc:
        print(f'map_controller: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
        rclpy.spin(node)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
