"""Moved to :mod:`geardyn.core.tomlfile` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.tomlfile`` is the same module object as ``geardyn.core.tomlfile``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import tomlfile as _moved

sys.modules[__name__] = _moved
