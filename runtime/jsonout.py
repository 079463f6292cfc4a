"""The JSON that geardyn prints (``--json``) and writes into report folders: one format, versioned.

Every JSON object geardyn emits carries ``"schema_version"`` (:data:`SCHEMA_VERSION`) as its
first key.  Its keys and units are documented in the README ("JSON output"); a change that
renames or removes a key, or changes a unit, raises the version and is listed there.  Adding
a key does not.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .finite import check_finite

SCHEMA_VERSION = 1


def jsonable(o):
    """Plain JSON types for a result tree: NumPy scalars and arrays converted, non-finite floats as None.

    Parameters
    ----------
    o : object
        dict, list, tuple, NumPy array or scalar, or a JSON scalar.

    Returns
    -------
    object
        The same tree with str keys, lists, and Python scalars.
    """
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return None if not np.isfinite(o) else float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    return o


def versioned(data: dict) -> dict:
    """``data`` with ``schema_version`` as its first key (a new dict; ``data`` is not changed)."""
    return {"schema_version": SCHEMA_VERSION, **{k: v for k, v in data.items() if k != "schema_version"}}


def dumps(data: dict, what: str, indent: int = 2, convert: bool = False) -> str:
    """The JSON text of a result, versioned, after refusing a non-finite number in it.

    Parameters
    ----------
    data : dict
        The result.
    what : str
        What it is, for the error message of :func:`runtime.finite.check_finite`.
    indent : int
        JSON indentation.
    convert : bool
        Pass the tree through :func:`jsonable` first (NumPy values; NaN/inf become null).
        Without it, NumPy floats are written through ``float``.

    Returns
    -------
    str
    """
    check_finite(data, what)
    out = versioned(jsonable(data) if convert else data)
    return json.dumps(out, indent=indent, default=float)


def write(path: Path, data: dict, what: str, indent: int = 2, convert: bool = False, newline: bool = True) -> None:
    """Write :func:`dumps` of ``data`` to ``path``."""
    Path(path).write_text(dumps(data, what, indent, convert) + ("\n" if newline else ""))
