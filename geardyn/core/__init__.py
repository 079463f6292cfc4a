"""The neutral model core of geardyn: what a gear-train model *is*.

Both the symbolic stage (:mod:`geardyn.derive`) and the numeric stage (:mod:`geardyn.runtime`)
import this package; it imports neither (tests/test_architecture.py checks it on the code).
It holds the model schema and its one-pass validation, units and errors, names, the
parameter descriptors, the registries of element kinds, mesh-stiffness laws,
transmission-error laws and boundary kinds, and the gear-geometry formulas the laws use.
Loading a model file runs no numerics: a law's numbers are computed when derive or
runtime asks for them.
"""
