"""Laws of a mesh: its stiffness over the mesh cycle (:mod:`.stiffness`) and its transmission error
(:mod:`.transmission_error`).  Each law is one class in one file of its package, registered by the
name a model file uses (``law = "..."``)."""
