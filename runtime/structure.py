"""Moved to :mod:`geardyn.core.structure` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.structure`` is the same module object as ``geardyn.core.structure``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import structure as _moved

sys.modules[__name__] = _moved
