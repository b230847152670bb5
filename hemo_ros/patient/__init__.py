"""The patient layer: what plays a model over time, above every model of the solver.

``build_model(case)`` (:mod:`hemo_ros.patient.model`) chooses the model of a case (1D
network, coupled 1D-axisymmetric, lumped loop); every model keeps the
:class:`~hemo_ros.patient.model.Model` protocol that the runners, vitals, scenarios and
reflexes here use. Like every room of the solver it depends on numpy and scipy only and never
imports rclpy, so it runs offline (``hemo-sim``) without ROS.
"""
from hemo_ros.patient.model import Model, build_model, check_models

__all__ = ['Model', 'build_model', 'check_models']
