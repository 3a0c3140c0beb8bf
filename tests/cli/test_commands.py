"""The command table of ``fleetwatch``, its entry points and what it prints on unexpected errors."""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path

import pytest

from fleetwatch import cli
from fleetwatch.commands import animate, plan, plot, replay, report, run, sweep

from .conftest import run_cli


def test_command_table_lists_every_command_once() -> None:
    """Every command module registers; --help lists them in the table's order."""
    names = [m.__name__.rsplit(".", 1)[1] for m in cli._COMMANDS]
    assert len(set(names)) == len(names) == 9
    help_text = cli.build_parser().format_help()
    positions = [help_text.index(f"    {n} ") for n in names]
    assert positions == sorted(positions)


@pytest.mark.parametrize(
    "module", [run, sweep, plot, report, replay, animate, plan], ids=lambda m: m.__name__
)
def test_entry_points_alike(module: object) -> None:
    """A command module exposes register(subparsers) and run(args) -> int, both in __all__."""
    assert {"register", "run"} <= set(module.__all__)  # type: ignore[attr-defined]
    params = list(inspect.signature(module.run).parameters)  # type: ignore[attr-defined]
    assert params == ["args"]
    parser = argparse.ArgumentParser()
    module.register(parser.add_subparsers())  # type: ignore[attr-defined]
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    (child,) = sub.choices.values()
    assert child.get_default("func") is module.run  # type: ignore[attr-defined]


def test_no_lookup_by_string() -> None:
    """cli.py imports its commands statically (visible to static analysis)."""
    source = Path(cli.__file__).read_text(encoding="utf-8")
    assert "importlib" not in source


def test_python_m_returns_the_exit_code(tmp_path: Path) -> None:
    """`python -m fleetwatch` ends with main's code: 2 on a user error, one stderr line."""
    done = run_cli(["plot", str(tmp_path / "missing")], tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1


def _failing(exc: BaseException) -> argparse.Namespace:
    def boom(args: argparse.Namespace) -> int:
        raise exc

    return argparse.Namespace(command="run", func=boom)


def test_os_error_is_one_line(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """An OSError from a command (disk full, permission) is one line naming the file, exit 2."""
    exc = OSError(28, "No space left on device", "/data/run/x.parquet")
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", lambda self, argv=None: _failing(exc))
    assert cli.main([]) == 2
    assert capsys.readouterr().err == "fleetwatch: error: No space left on device: /data/run/x.parquet\n"


def test_bug_is_one_line_unless_asked(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """An unexpected exception prints one 'internal error' line with exit 1; with
    FLEETWATCH_TRACEBACK=1 it propagates (for developers)."""
    monkeypatch.delenv("FLEETWATCH_TRACEBACK", raising=False)
    monkeypatch.setattr(
        argparse.ArgumentParser, "parse_args", lambda self, argv=None: _failing(ZeroDivisionError("x\ny"))
    )
    assert cli.main([]) == 1
    err = capsys.readouterr().err
    assert err.startswith("fleetwatch: internal error: ZeroDivisionError: x (") and err.count("\n") == 1
    monkeypatch.setenv("FLEETWATCH_TRACEBACK", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main([])


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["fly"], "fleetwatch: error: argument COMMAND: invalid choice: 'fly'"),
        (["run", "--seed", "x"], "fleetwatch: error: run: argument --seed: invalid int value: 'x'"),
        (["network", "info", "--bogus"], "fleetwatch: error: unrecognized arguments: --bogus"),
    ],
)
def test_usage_errors_are_one_line(
    argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """A usage error is one line naming the command and its --help, exit 2 (no usage block)."""
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(expected) and "--help" in err
