"""Moved to :mod:`geardyn.core.geometry_law` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.geometry_law`` is the same module object as ``geardyn.core.geometry_law``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import geometry_law as _moved

sys.modules[__name__] = _moved
