"""Moved to :mod:`geardyn.core.fillet` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.fillet`` is the same module object as ``geardyn.core.fillet``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import fillet as _moved

sys.modules[__name__] = _moved
