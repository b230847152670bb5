"""hemo_ros: a ROS 2 virtual patient built on a finite-element blood-flow solver.

Subpackages
-----------
case
    Case files: the schema (frozen dataclasses, model names), loading and validation, dump.
    Imports nothing of the solver.
solver
    Every model (1D network, axisymmetric, coupled; numpy/scipy only, never rclpy), the
    ``Model`` protocol, ``build_model(case)`` and the offline runner.
io
    Files that need no ROS node: run CSVs, MCAP logging and export.
ros
    The rclpy adapter: the ``hemo_node`` node, its solver thread and command-line tools.
studies, importers
    Comparison studies; openBF and svOneDSolver case importers.

The offline simulator is :mod:`hemo_ros.cli` (``hemo-sim``); docs/architecture.md shows the
data flow. All quantities are SI (m, s, kg, Pa, m^3/s) unless a name carries a display unit
(``p_mmhg``).
"""

__version__ = '0.1.0'
