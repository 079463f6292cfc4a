"""House style: ruff (configured in ``pyproject.toml`` ``[tool.ruff]``) is clean on the whole tree.

ruff is a test dependency (the ``[test]`` extra), so this test runs wherever the suite runs; it is
never skipped.  The whole tree is checked (``.gitignore`` is respected: no ``.venv``), notebooks
included.  ``NOT_YET_CLEAN`` is a temporary list of files that are being rewritten by their owner
right now (issue 11); each owner lands a clean version and the entry goes.  Every other file, and
every new file, must be clean.  The list only shrinks: it must end empty.
"""
from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# file (relative to the repository root) -> its owner this session (see issue 11).
NOT_YET_CLEAN: dict[str, str] = {
}


def _ruff_violations() -> dict[str, list[str]]:
    """Run ``ruff check`` on the repository; return {relative path: ["line:col CODE message", ...]}."""
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "json", "."],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode in (0, 1), f"ruff failed to run (exit {proc.returncode}):\n{proc.stderr}"
    out: dict[str, list[str]] = {}
    for d in json.loads(proc.stdout):
        rel = Path(d["filename"]).resolve().relative_to(ROOT).as_posix()
        loc = d["location"]
        where = f"cell {d['cell']}, " if d.get("cell") else ""
        out.setdefault(rel, []).append(f"{where}{loc['row']}:{loc['column']} {d['code']} {d['message']}")
    return out


def test_ruff_clean_on_the_whole_tree():
    """Every file outside ``NOT_YET_CLEAN`` passes ``ruff check`` with the project's configuration."""
    found = _ruff_violations()
    dirty = {f: v for f, v in found.items() if f not in NOT_YET_CLEAN}
    report = "\n".join(f"{f}:\n    " + "\n    ".join(v) for f, v in sorted(dirty.items()))
    assert not dirty, f"ruff finds problems (run `ruff check --fix .`, then fix the rest by hand):\n{report}"
    cleaned = sorted(f for f in NOT_YET_CLEAN if f not in found)
    if cleaned:
        warnings.warn(f"now clean, remove from NOT_YET_CLEAN in tests/test_style.py: {cleaned}", stacklevel=1)


def test_ruff_is_configured_in_pyproject():
    """The configuration the test relies on is the committed one: line length, rule set, justified ignores."""
    import tomllib

    text = (ROOT / "pyproject.toml").read_text()
    cfg = tomllib.loads(text)["tool"]["ruff"]
    assert cfg["line-length"] == 140
    assert {"E", "F", "W", "I", "B", "UP"} <= set(cfg["lint"]["select"])
    # every ignored rule carries a one-line justification comment on its own line in pyproject.toml
    for code in cfg["lint"].get("ignore", []):
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f'"{code}"'))
        assert "#" in line and len(line.split("#", 1)[1].strip()) > 10, f"{code} is ignored without a reason"
