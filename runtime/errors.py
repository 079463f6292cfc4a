"""Moved to :mod:`geardyn.core.errors` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.errors`` is the same module object as ``geardyn.core.errors``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import errors as _moved

sys.modules[__name__] = _moved
