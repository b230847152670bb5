"""The 1D network model and its compiled step.

Quadratic elements along each vessel, junctions and boundary rows, solved with any lumped
blocks as one Newton system per time step (:class:`~hemo_ros.oned.simulation.Simulation`).
"""
