"""Atomic output: complete files only, usual permissions, nothing left on failure."""

from __future__ import annotations

import os
import stat

import pytest

from comfortkit.runtime.writing import atomic_path, write_text_atomic


def test_a_finished_file_has_the_usual_permissions(tmp_path):
    target = tmp_path / "report.csv"
    write_text_atomic(target, "a,b\n")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    assert target.read_text() == "a,b\n"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as temporary:
            temporary.write_text("half")
            raise RuntimeError("crash mid-way")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_only_our_temporaries_of_dead_processes_are_removed(tmp_path):
    import subprocess
    import sys

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    stale = tmp_path / f".zdp.{dead}-k3j2.part.csv"
    live = tmp_path / f".zdp.{os.getpid()}-a1b2.part.csv"  # a run still going (this one)
    others = [
        tmp_path / ".zdp.backup.part.csv",
        tmp_path / f".zdp.{dead}-k3j2.part.txt",
        tmp_path / f".notes.{dead}-x.part.csv",
    ]
    for path in [stale, live, *others]:
        path.write_text("x")
    write_text_atomic(tmp_path / "zdp.csv", "frame\n")
    assert not stale.exists()
    assert live.exists() and all(p.exists() for p in others)
