"""Numerics without physics: Gauss rules, time schemes, Newton outcomes, the deferred JIT.

The lowest room of the solver: it imports nothing of hemo_ros.
"""
