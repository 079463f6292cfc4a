"""Exceptions shared by every stage.  No SymPy, no CasADi."""
from __future__ import annotations

from dataclasses import dataclass


def short_repr(value: object, limit: int = 100) -> str:
    """repr(value), cut after `limit` characters with the full length stated (a hostile value stays short)."""
    r = repr(value)
    if len(r) <= limit:
        return r
    return f"{r[:limit]}... ({len(r)} characters)"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where, what value, what is wrong, how to fix it."""

    field: str
    value: object
    message: str
    fix: str

    def __str__(self) -> str:
        return f"{self.field} = {short_repr(self.value)}: {self.message}. Fix: {self.fix}"


class GeardynError(Exception):
    """Base class for every error geardyn raises on purpose."""


class ModelError(GeardynError, ValueError):
    """An input (model file, problem file, argument) has one or more problems.

    All problems found in one validation pass are reported together.
    """

    def __init__(self, problems: list[Problem], source: str = "input"):
        self.problems = list(problems)
        self.source = source
        lines = [f"{len(self.problems)} problem(s) in {source}:"]
        lines += [f"  - {p}" for p in self.problems]
        super().__init__("\n".join(lines))


class StaleModelError(GeardynError, RuntimeError):
    """The generated artefacts do not match the current derivation inputs."""


class EmittedCodeError(GeardynError, RuntimeError):
    """Generated Python source is not the plain CasADi arithmetic the emitter writes (never written, never run)."""


class SolverError(GeardynError, RuntimeError):
    """A numerical solve failed (integration blew up, Ipopt did not converge, ...)."""
