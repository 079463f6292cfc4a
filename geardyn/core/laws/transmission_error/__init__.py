"""Transmission-error laws e(phi) of a mesh: one class per law, one law per file (interface: :mod:`.base`)."""
