"""Moved to :mod:`geardyn.core.mesh_stiffness` (issue 11); the figures are in :mod:`geardyn.runtime.plots_mesh`.

Transitional re-export for existing callers; import from geardyn.core.mesh_stiffness in new code.
"""
from geardyn.core.mesh_stiffness import *  # noqa: F401,F403
from geardyn.core.mesh_stiffness import __all__ as _core_all

from .plots_mesh import plot_compliance_terms, plot_mesh_stiffness  # noqa: F401

__all__ = [*_core_all, "plot_mesh_stiffness", "plot_compliance_terms"]
