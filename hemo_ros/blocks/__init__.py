"""Heart and lumped circulation: 0D blocks joined to the 1D arteries in one implicit system.

:mod:`.kernels` holds the compiled rows and tangent entries of every block; :mod:`.elements` the
block contract (each block stamps its rows) and the registry; :mod:`.circuit` gathers a case's
blocks into the arrays the kernels take; :mod:`.activation` the chambers' two-Hill activation;
:mod:`.model` a circulation without 1D vessels as a :class:`~hemo_ros.patient.model.Model`.
"""
