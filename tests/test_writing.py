"""Atomic output: complete files only, usual permissions, nothing left on failure."""

from __future__ import annotations

import os
import stat

import pytest

from comfortkit.writing import atomic_path, write_text_atomic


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
