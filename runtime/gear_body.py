"""Moved to :mod:`geardyn.core.gear_body` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.gear_body`` is the same module object as ``geardyn.core.gear_body``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import gear_body as _moved

sys.modules[__name__] = _moved
