"""Run the documentation: every code block of README.md and docs/*.md is a test.

Conventions (also described for writers in docs/README.md):

- Every ```python block runs, in file order, in one namespace per Markdown file
  (``__name__ == "__main__"``), with a fresh temporary working directory per file.
- A ```output block that follows a ```python block (only blank lines between) is
  the expected standard output of that block. Trailing spaces are ignored. Inside an
  expected line, ``...`` matches any text on that line (timings, paths); a line that
  is only ``...`` matches any number of lines.
- A block that cannot run offline or quickly (a ``place:`` download, a full MILP run,
  a Ray cluster) carries ``<!-- skip-test: reason -->`` on the line(s) right before its
  opening fence. The test is then reported as skipped with that reason, never dropped.
- In ```console / ```bash blocks every ``fleetwatch ...`` command line must parse with
  ``fleetwatch.cli.build_parser()``; lines with a ``<placeholder>`` are not checked.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from fleetwatch.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
DOC_FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```(\S*)\s*$")
_SKIP = re.compile(r"^<!--\s*skip-test:\s*(.+?)\s*-->\s*$")
_CONSOLE = {"console", "bash", "sh", "shell"}


@dataclass
class Block:
    """One fenced code block of a Markdown file."""

    path: Path
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    skip: str | None = None
    expected: str | None = None

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def parse_blocks(path: Path) -> list[Block]:
    """The fenced blocks of ``path``, with skip markers and expected outputs attached."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    prev_end = -1
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i].strip())
        if not m:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        block = Block(path, i + 1, m.group(1), "\n".join(lines[i + 1 : j]) + "\n")
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        skip = _SKIP.match(lines[k].strip()) if k >= 0 else None
        if skip:
            block.skip = skip.group(1)
        prev = blocks[-1] if blocks else None
        gap = lines[prev_end + 1 : i] if prev is not None else ["start"]
        if (
            block.lang == "output"
            and prev is not None
            and prev.lang == "python"
            and not any(g.strip() for g in gap)
        ):
            prev.expected = block.code
        else:
            blocks.append(block)
        prev_end = j
        i = j + 1
    return blocks


def output_matches(expected: str, actual: str) -> bool:
    """Whether ``actual`` matches ``expected`` with the ``...`` wildcards above."""
    parts = []
    for line in expected.rstrip("\n").split("\n"):
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append(re.escape(line.rstrip()).replace(r"\.\.\.", r"[^\n]*") + r"\n")
    norm = "\n".join(line.rstrip() for line in actual.rstrip("\n").split("\n")) + "\n"
    return re.fullmatch("".join(parts), norm) is not None


def command_lines(code: str) -> list[list[str]]:
    """The ``fleetwatch`` argument vectors of a console block (prompt and comments removed)."""
    out = []
    for raw in code.splitlines():
        line = raw.strip().removeprefix("$ ")
        for part in line.split("&&"):
            words = shlex.split(part, comments=True)
            if words and words[0] == "fleetwatch" and not any("<" in w for w in words):
                out.append(words[1:])
    return out


@dataclass
class _FileState:
    """Namespace and working directory shared by the python blocks of one file."""

    workdir: Path
    namespace: dict[str, Any] = field(default_factory=lambda: {"__name__": "__main__"})
    failed: str | None = None


def _python_blocks() -> list[Any]:
    params = []
    for path in DOC_FILES:
        for block in parse_blocks(path):
            if block.lang == "python":
                params.append(pytest.param(block, id=block.where))
    return params


def _console_blocks() -> list[Any]:
    return [
        pytest.param(block, id=block.where)
        for path in DOC_FILES
        for block in parse_blocks(path)
        if block.lang in _CONSOLE and command_lines(block.code)
    ]


@pytest.fixture(scope="module")
def file_states() -> dict[Path, _FileState]:
    """One state per Markdown file, created on first use."""
    return {}


@pytest.mark.parametrize("block", _python_blocks())
def test_python_block(
    block: Block,
    file_states: dict[Path, _FileState],
    tmp_path_factory: pytest.TempPathFactory,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A python block of the docs runs without error and prints its ```output block."""
    if block.path not in file_states:
        file_states[block.path] = _FileState(tmp_path_factory.mktemp(block.path.stem))
    state = file_states[block.path]
    if block.skip is not None:
        pytest.skip(f"marked in the Markdown: {block.skip}")
    if state.failed is not None:
        pytest.fail(f"an earlier block of this file failed ({state.failed}); fix it first")
    # The sweep runner's forkserver imports its preload modules before it takes the
    # parent's sys.path (CPython's forkserver.main), so a relative PYTHONPATH such as
    # ``src`` would resolve against the temporary directory and load another copy.
    if os.environ.get("PYTHONPATH"):
        entries = os.environ["PYTHONPATH"].split(os.pathsep)
        monkeypatch.setenv("PYTHONPATH", os.pathsep.join(str(Path(e).resolve()) for e in entries if e))
    monkeypatch.chdir(state.workdir)
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            exec(compile(block.code, block.where, "exec"), state.namespace)
    except BaseException:
        state.failed = block.where
        pytest.fail(f"{block.where} raised:\n{traceback.format_exc()}", pytrace=False)
    if block.expected is not None and not output_matches(block.expected, buf.getvalue()):
        state.failed = block.where
        pytest.fail(
            f"{block.where}: printed output differs from its ```output block.\n"
            f"--- expected\n{block.expected}--- actual\n{buf.getvalue()}"
        )


@pytest.mark.parametrize("block", _console_blocks())
def test_console_block_parses(block: Block) -> None:
    """Every ``fleetwatch ...`` line of a console block is accepted by the CLI parser."""
    if block.skip is not None:
        pytest.skip(f"marked in the Markdown: {block.skip}")
    parser = build_parser()
    for argv in command_lines(block.code):
        try:
            parser.parse_args(argv)
        except SystemExit:
            pytest.fail(f"{block.where}: `fleetwatch {shlex.join(argv)}` does not parse")


def test_output_matching_rules() -> None:
    """The ``...`` wildcards match inside a line and across lines, and nothing else does."""
    assert output_matches("a 1.5 s\n", "a 1.5 s  \n")
    assert output_matches("took ... s\n", "took 0.25 s\n")
    assert not output_matches("took ... s\n", "took 0.25 ms\n")
    assert output_matches("head\n...\ntail\n", "head\nx\ny\ntail\n")
    assert output_matches("head\n...\ntail\n", "head\ntail\n")
    assert not output_matches("a\n", "b\n")
    assert not output_matches("a\n", "a\nb\n")


def test_block_parsing(tmp_path: Path) -> None:
    """Skip markers and ```output blocks attach to the block they precede or follow."""
    md = tmp_path / "x.md"
    md.write_text(
        "<!-- skip-test: needs a network -->\n```python\nprint(1)\n```\n\n"
        "```python\nprint(2)\n```\n\n```output\n2\n```\n\ntext\n\n```output\nlone\n```\n",
        encoding="utf-8",
    )
    blocks = parse_blocks(md)
    assert [(b.lang, b.skip, b.expected) for b in blocks] == [
        ("python", "needs a network", None),
        ("python", None, "2\n"),
        ("output", None, None),
    ]


def test_command_lines() -> None:
    """Prompts, comments and ``&&`` chains are handled; placeholder lines are left out."""
    code = "$ fleetwatch run --seed 1   # comment\npip install . && fleetwatch plot x\nfleetwatch <cmd>\n"
    assert command_lines(code) == [["run", "--seed", "1"], ["plot", "x"]]
