"""Moved to :mod:`geardyn.core.plausibility` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.plausibility`` is the same module object as ``geardyn.core.plausibility``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import plausibility as _moved

sys.modules[__name__] = _moved
