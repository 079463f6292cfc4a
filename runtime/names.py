"""Moved to :mod:`geardyn.core.names` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.names`` is the same module object as ``geardyn.core.names``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import names as _moved

sys.modules[__name__] = _moved
