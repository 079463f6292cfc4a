"""Moved to :mod:`geardyn.core.units` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.units`` is the same module object as ``geardyn.core.units``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import units as _moved

sys.modules[__name__] = _moved
