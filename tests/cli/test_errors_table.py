"""docs/errors.md and the script that makes it (bench/cli_errors.py) stay in step."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("cli_errors", ROOT / "bench" / "cli_errors.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["cli_errors"] = module  # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules["cli_errors"]
    return module


def test_cases_are_many_and_distinct() -> None:
    """At least 105 kinds of bad input, each kind named once within its group."""
    cases = _script().cases()
    assert len(cases) >= 105
    keys = [(c.group, c.kind) for c in cases]
    assert len(set(keys)) == len(keys)
    assert len({c.group for c in cases}) >= 7


def test_table_lists_every_case() -> None:
    """docs/errors.md has one row per case of the script, in the script's order (re-run the
    script after adding a case)."""
    cases = _script().cases()
    rows = [
        line.split(" | ")[1]
        for line in (ROOT / "docs" / "errors.md").read_text(encoding="utf-8").splitlines()
        if line.startswith("| ") and line.split(" | ")[0].lstrip("| ").isdigit()
    ]
    assert rows == [c.kind.replace("|", "\\|") for c in cases]
