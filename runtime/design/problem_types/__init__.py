"""The registry of design problem types: one class per type, one file each.

Adding a type: a new module here with a :class:`ProblemType` subclass (and its objective, a
``terms.Objective``), and one entry in ``_TYPES``.  Nothing else in the design package branches
on a type's name.
"""
from __future__ import annotations

from types import MappingProxyType

from .base import ProblemType
from .frequency_placement import FrequencyPlacement
from .lightest_shaft import LightestShaft
from .quiet_shaft import MEASURES, QuietShaft

_TYPES = (QuietShaft, FrequencyPlacement, LightestShaft)
PROBLEM_TYPES = MappingProxyType({cls.name: cls() for cls in _TYPES})  # read-only: name -> type


def problem_type(name: str) -> ProblemType:
    """The registered problem type called `name` (KeyError for an unknown one; the schema reports it first)."""
    return PROBLEM_TYPES[name]


__all__ = ["MEASURES", "PROBLEM_TYPES", "ProblemType", "problem_type"]
