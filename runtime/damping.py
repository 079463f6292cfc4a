"""Moved to :mod:`geardyn.core.damping` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.damping`` is the same module object as ``geardyn.core.damping``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import damping as _moved

sys.modules[__name__] = _moved
