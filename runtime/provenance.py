"""Moved to :mod:`geardyn.core.provenance` (issue 11: the model core imports neither derive nor runtime).

Transitional alias: ``geardyn.runtime.provenance`` is the same module object as ``geardyn.core.provenance``
(so monkeypatching and private names keep working).  Import from geardyn.core in new code.
"""
import sys

from geardyn.core import provenance as _moved

sys.modules[__name__] = _moved
