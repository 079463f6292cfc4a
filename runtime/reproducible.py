"""Moved to :mod:`geardyn.core.reproducible` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.reproducible`` is the same module object as ``geardyn.core.reproducible``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import reproducible as _moved

sys.modules[__name__] = _moved
