"""Moved to the model core (issue 11): :mod:`geardyn.core.model` (schema), :mod:`geardyn.core.loading`,
:mod:`geardyn.core.validation`, :mod:`geardyn.core.laws` (mesh laws), :mod:`geardyn.core.kinematics`.

Transitional re-export of the names other modules import from here; import from geardyn.core in new code.
"""
from geardyn.core.fourier import fourier_fit  # noqa: F401
from geardyn.core.kinematics import contact_ratio  # noqa: F401
from geardyn.core.laws.stiffness.rectangular import rectangular_window, window_constants  # noqa: F401
from geardyn.core.loading import (  # noqa: F401
    builtin_model_names,
    builtin_model_path,
    canonical_hash,
    is_builtin,
    load_model,
    model_from_dict,
    resolve_model_path,
)
from geardyn.core.model import *  # noqa: F401,F403
from geardyn.core.validation import derived_identifier_clashes  # noqa: F401
