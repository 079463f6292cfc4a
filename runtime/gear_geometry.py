"""Moved to :mod:`geardyn.core.gear_geometry` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.gear_geometry`` is the same module object as ``geardyn.core.gear_geometry``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import gear_geometry as _moved

sys.modules[__name__] = _moved
