"""Moved to :mod:`geardyn.core.emitted_code` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.emitted_code`` is the same module object as ``geardyn.core.emitted_code``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import emitted_code as _moved

sys.modules[__name__] = _moved
