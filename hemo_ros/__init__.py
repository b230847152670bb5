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

Importing the package sets ``OPENBLAS_NUM_THREADS=1`` unless it is already set (see below).
"""
import os

__version__ = '0.1.0'

# One OpenBLAS thread unless the user set another count. Linear algebra here is small or sparse
# (SuperLU and compiled kernels), and each OpenBLAS copy (numpy's, scipy's) would otherwise start
# worker threads that busy-wait about 0.1 s of CPU when loaded, start-up time taken from the
# solver on a 2-core machine. It must be set before numpy is first imported, hence here.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
