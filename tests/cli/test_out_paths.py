"""Bad output and input paths on the command line: one line, exit 2, nothing written."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from fleetwatch.cli import build_parser
from fleetwatch.commands._paths import staged_dir, staged_file

ErrorLine = Callable[[list[str]], str]

# Commands whose --out is a folder, with the arguments before --out.
DIR_OUT = ("run", "sweep", "plot", "report")
FILE_OUT = ("replay", "animate")


def _argv(command: str, out: Path, run_folder: Path, results: Path, sweep_file: Path) -> list[str]:
    before = {
        "run": ["run", "--strategy", "shortest", "--drones", "2", "--parcels", "2", "--quiet"],
        "sweep": ["sweep", str(sweep_file), "--workers", "1", "--no-progress"],
        "plot": ["plot", str(run_folder)],
        "report": ["report", str(results), "--no-plots"],
        "replay": ["replay", str(run_folder)],
        "animate": ["animate", str(run_folder), "--no-progress"],
    }[command]
    return [*before, "--out", str(out)]


@pytest.mark.parametrize("command", DIR_OUT)
def test_out_folder_is_a_file(
    command: str,
    tmp_path: Path,
    run_folder: Path,
    results: Path,
    sweep_file: Path,
    one_line_error: ErrorLine,
) -> None:
    """--out naming an existing file (a folder is expected): one line, exit 2, the file untouched."""
    out = tmp_path / "taken"
    out.write_text("keep me", encoding="utf-8")
    line = one_line_error(_argv(command, out, run_folder, results, sweep_file))
    assert f"--out {out} is a file" in line
    assert out.read_text(encoding="utf-8") == "keep me"


@pytest.mark.parametrize("command", FILE_OUT)
def test_out_file_is_a_folder(
    command: str,
    tmp_path: Path,
    run_folder: Path,
    results: Path,
    sweep_file: Path,
    one_line_error: ErrorLine,
) -> None:
    """--out naming an existing folder where a file is expected: one line, exit 2."""
    out = tmp_path / "folder.html"
    out.mkdir()
    line = one_line_error(_argv(command, out, run_folder, results, sweep_file))
    assert f"--out {out} is a folder" in line


@pytest.mark.parametrize("command", DIR_OUT + FILE_OUT)
def test_out_below_a_file(
    command: str,
    tmp_path: Path,
    run_folder: Path,
    results: Path,
    sweep_file: Path,
    one_line_error: ErrorLine,
) -> None:
    """--out inside a path whose parent is a file: one line naming that file, exit 2, nothing made."""
    blocker = tmp_path / "blocker"
    blocker.write_text("", encoding="utf-8")
    out = blocker / "sub" / ("out.gif" if command == "animate" else "out.html")
    line = one_line_error(_argv(command, out, run_folder, results, sweep_file))
    assert f"{blocker} is a file, not a folder" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker", "one.toml"]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
@pytest.mark.parametrize("command", DIR_OUT + FILE_OUT)
def test_out_not_writable(
    command: str,
    tmp_path: Path,
    run_folder: Path,
    results: Path,
    sweep_file: Path,
    one_line_error: ErrorLine,
) -> None:
    """--out in a folder without write permission: one line saying so, exit 2."""
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        name = "out.gif" if command == "animate" else "out"
        line = one_line_error(_argv(command, locked / name, run_folder, results, sweep_file))
        assert "permission denied" in line
    finally:
        locked.chmod(0o700)


@pytest.mark.parametrize("command", ("plot", "replay", "animate"))
def test_missing_run_folder(command: str, tmp_path: Path, one_line_error: ErrorLine) -> None:
    """A run folder that does not exist, or is a file: one line, exit 2."""
    line = one_line_error([command, str(tmp_path / "nothing")])
    assert "not found" in line
    (tmp_path / "file").write_text("", encoding="utf-8")
    one_line_error([command, str(tmp_path / "file")])


def test_not_a_run_folder(tmp_path: Path, one_line_error: ErrorLine) -> None:
    """An existing folder without config.toml is named as not a run folder, and nothing is written."""
    line = one_line_error(["plot", str(tmp_path)])
    assert "not a run folder" in line
    assert list(tmp_path.iterdir()) == []


def test_report_missing_results(tmp_path: Path, one_line_error: ErrorLine) -> None:
    """report on a missing results folder: one line, exit 2, and no report folder created there."""
    line = one_line_error(["report", str(tmp_path / "nothing")])
    assert "not found" in line
    assert not (tmp_path / "nothing").exists()


def test_help_texts_name_no_private_paths() -> None:
    """No help text of any command or action points into the developers' shared folder."""
    parser = build_parser()
    texts = [parser.format_help()]
    stack = [parser]
    while stack:
        p = stack.pop()
        for action in p._actions:
            choices = getattr(action, "choices", None)
            if isinstance(choices, dict):
                for sub in choices.values():
                    texts.append(sub.format_help())
                    stack.append(sub)
    assert len(texts) > 8
    for text in texts:
        assert "../shared" not in text and "/work/shared" not in text


def test_staged_dir_keeps_target_on_error(tmp_path: Path) -> None:
    """An error inside staged_dir leaves an existing folder as it was and removes a new one."""
    old = tmp_path / "old"
    old.mkdir()
    (old / "a.txt").write_text("old", encoding="utf-8")
    with pytest.raises(RuntimeError), staged_dir(old) as tmp:
        (tmp / "a.txt").write_text("new", encoding="utf-8")
        raise RuntimeError
    assert [p.name for p in old.iterdir()] == ["a.txt"]
    assert (old / "a.txt").read_text(encoding="utf-8") == "old"
    new = tmp_path / "x" / "y" / "new"
    with pytest.raises(KeyboardInterrupt), staged_dir(new) as tmp:
        (tmp / "half").write_text("", encoding="utf-8")
        raise KeyboardInterrupt
    assert not (tmp_path / "x").exists()


def test_staged_dir_moves_entries_and_keeps_others(tmp_path: Path) -> None:
    """On success the new entries replace same-named ones; other entries of the folder stay."""
    out = tmp_path / "out"
    (out / "sub").mkdir(parents=True)
    (out / "sub" / "stale.txt").write_text("", encoding="utf-8")
    (out / "mine.txt").write_text("user", encoding="utf-8")
    with staged_dir(out) as tmp:
        (tmp / "sub").mkdir()
        (tmp / "sub" / "fresh.txt").write_text("", encoding="utf-8")
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt", "sub"]
    assert [p.name for p in (out / "sub").iterdir()] == ["fresh.txt"]


def test_staged_file(tmp_path: Path) -> None:
    """staged_file keeps the suffix, renames on success and leaves nothing on an interrupt."""
    out = tmp_path / "deep" / "page.html"
    with pytest.raises(KeyboardInterrupt), staged_file(out) as tmp:
        assert tmp.suffix == ".html" and tmp.parent == out.parent
        tmp.write_text("half", encoding="utf-8")
        raise KeyboardInterrupt
    assert not (tmp_path / "deep").exists()
    with staged_file(out) as tmp:
        tmp.write_text("whole", encoding="utf-8")
    assert out.read_text(encoding="utf-8") == "whole"
    assert [p.name for p in out.parent.iterdir()] == ["page.html"]


@pytest.mark.parametrize("command", DIR_OUT + FILE_OUT)
def test_out_not_writable_message(
    command: str,
    tmp_path: Path,
    run_folder: Path,
    results: Path,
    sweep_file: Path,
    one_line_error: ErrorLine,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The permission check's message when the OS refuses writing (faked: tests may run as root)."""
    target = tmp_path / "ro"
    target.mkdir()

    def access(path: str | os.PathLike[str], mode: int) -> bool:
        return Path(path) != target

    monkeypatch.setattr("fleetwatch.commands._paths.os.access", access)
    name = "out.gif" if command == "animate" else "out"
    line = one_line_error(_argv(command, target / name, run_folder, results, sweep_file))
    assert f"cannot write in {target} (permission denied)" in line
