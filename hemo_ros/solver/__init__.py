"""Numerical core of hemo_ros: every model (1D network, axisymmetric, coupled) and its runner.

This package depends on numpy and scipy only and must never import rclpy, so that it can be
tested, benchmarked and driven offline (``hemo-sim``) without ROS. ``build_model(case)``
(:mod:`hemo_ros.solver.model`) chooses the model of a case; every model keeps the
:class:`~hemo_ros.solver.model.Model` protocol.
"""
from hemo_ros.solver.model import Model, build_model, check_models

__all__ = ['Model', 'build_model', 'check_models']
