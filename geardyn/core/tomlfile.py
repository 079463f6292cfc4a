"""Read an untrusted TOML input file (a model or a design problem) with bounded resources.

A model or problem file is data from someone else.  Before it is parsed it must be
small UTF-8 text; after parsing its tables and arrays must be shallow.  Every
refusal is a :class:`~geardyn.core.errors.ModelError` naming the file, the
limit and the fix, never a ``UnicodeDecodeError`` or a ``RecursionError``.

Limits (stated, generous for a hand-written file):

* ``MAX_INPUT_BYTES`` = 4 MiB: the built-in models are 2-6 kB; a tabulated mesh
  stiffness of 10 000 samples is about 0.2 MB.
* ``MAX_NESTING`` = 16 levels of tables and arrays: the deepest built-in entry,
  ``meshes.S1.transmission_error.harmonics[0]``, is 6 levels deep counting the
  document itself (2 levels of brackets on one line).
  Python's ``tomllib`` parses nested arrays and inline tables recursively, so a
  file nested a few hundred levels deep would otherwise exhaust the interpreter's
  recursion limit.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import ModelError, Problem

MAX_INPUT_BYTES = 4 * 1024 * 1024
MAX_NESTING = 16


def read_toml(path, what: str = "model file") -> dict:
    """Parse the TOML file at `path`; raise ModelError for anything that is not small, shallow UTF-8 TOML.

    Parameters
    ----------
    path : str or Path
        The file (already known to exist).
    what : str
        How the file is named in messages, e.g. ``"model file"``.

    Returns
    -------
    dict
        The parsed document.
    """
    path = Path(path)
    src = str(path)

    def fail(value, message, fix):
        raise ModelError([Problem(src, value, message, fix)], src)

    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        fail("(file)", f"cannot be read ({exc.strerror or exc})", f"give a readable {what}")
    if len(raw) > MAX_INPUT_BYTES:
        fail(f"more than {MAX_INPUT_BYTES} bytes", f"too large for a {what} (limit {MAX_INPUT_BYTES // 2**20} MiB)",
             f"a {what} is a few kB of text; check that this is the right file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        fail(f"byte {exc.start} = 0x{raw[exc.start]:02x}", "is not UTF-8 text (a binary file or another text encoding)",
             f"give a {what} saved as UTF-8 text (TOML files must be UTF-8)")
    depth = _bracket_depth(text)
    if depth > MAX_NESTING:
        fail(f"nested {depth} levels deep", f"arrays or inline tables are nested more than {MAX_NESTING} levels deep",
             f"a {what} needs at most 2 levels of brackets in one value; flatten the nesting")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        fail("(file)", f"not valid TOML: {exc}", "fix the TOML syntax")
    except RecursionError:  # cannot happen below MAX_NESTING; kept so that it is never a traceback
        fail("(file)", "nested too deeply to parse", "flatten the nesting")
    depth = nesting_depth(data)
    if depth > MAX_NESTING:
        fail(f"nested {depth} levels deep", f"tables and arrays are nested more than {MAX_NESTING} levels deep",
             f"a {what} needs at most 6 levels; flatten the nesting")
    return data


def _bracket_depth(text: str) -> int:
    """Upper bound of the nesting of [ and { outside strings and comments (linear scan, no recursion).

    Table headers ``[a.b]`` count as one level; quoted strings (basic, literal and
    multi-line) and comments are skipped, so a bracket inside a string does not count.
    """
    depth = best = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            q3 = text.startswith(c * 3, i)
            end = c * 3 if q3 else c
            j = i + len(end)
            while j < n:
                if c == '"' and text[j] == "\\":
                    j += 2
                    continue
                if text.startswith(end, j):
                    break
                if not q3 and text[j] == "\n":
                    break
                j += 1
            i = j + len(end)
            continue
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j + 1
            continue
        if c in "[{":
            depth += 1
            best = max(best, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return best


def nesting_depth(obj) -> int:
    """Depth of nested dicts and lists (a scalar is 0), computed without recursion."""
    best = 0
    stack = [(obj, 0)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, dict):
            best = max(best, d + 1)
            stack.extend((v, d + 1) for v in o.values())
        elif isinstance(o, list):
            best = max(best, d + 1)
            stack.extend((v, d + 1) for v in o)
    return best
