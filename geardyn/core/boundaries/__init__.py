"""Boundary kinds: how the motor and the load act on their gears (``[boundary.ROLE] rotation = "..."``).

One class per kind, one kind per file, registered in :data:`.base.BOUNDARY_KINDS` (interface: :mod:`.base`).
"""
