"""Mesh-stiffness laws k(phi) over the mesh phase: one class per law, one law per file.

Add a law by adding a module here with a subclass of :class:`~.base.StiffnessLaw` decorated
with ``@STIFFNESS_LAWS.register`` (see :mod:`.base` for the interface).
"""
