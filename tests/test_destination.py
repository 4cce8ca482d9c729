"""auvmission.destination: a destination that cannot be written is refused before the work, with
the reason in words, and the check leaves nothing behind."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from auvmission.destination import check_file, check_folder, check_names, reason, top_entries, untouched
from auvmission.errors import OutputError


def test_a_file_where_the_folder_should_be_is_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match=r"it is a file, not a folder; nothing was written"):
        check_folder(tmp_path / "f", ["a.txt"])
    with pytest.raises(OutputError, match=r"f is a file, not a folder"):
        check_file(tmp_path / "f" / "m.plan")


def test_a_folder_where_an_output_file_should_be_is_refused(tmp_path: Path) -> None:
    (tmp_path / "a.txt").mkdir()
    with pytest.raises(OutputError, match=r"a\.txt: it is a folder, not a file"):
        check_folder(tmp_path, ["a.txt"])


def test_the_checks_leave_nothing_behind(tmp_path: Path) -> None:
    check_folder(tmp_path / "new" / "deeper", ["a.txt", "s1/b.txt"])
    check_file(tmp_path / "x" / "m.plan")
    assert list(tmp_path.iterdir()) == []


def test_names_are_plain_or_one_folder_deep() -> None:
    assert top_entries(check_names(["a", "s1/b", "s1/c", "d"])) == ["a", "s1", "d"]
    for bad in (["../a"], [".hidden"], ["a/b/c"], ["a", "a"], ["s", "s/t"]):
        with pytest.raises(ValueError, match="output name"):
            check_names(bad)


def test_reasons_are_words_and_untouched_says_what_is_there(tmp_path: Path) -> None:
    assert (
        reason(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
        == "no space left on the device (the disk is full, or out of inodes)"
    )
    assert reason(OSError("[Errno 5] Odd thing")) == "odd thing"
    assert untouched(tmp_path) == f"{tmp_path} is as it was before"
    assert untouched(tmp_path / "no") == f"nothing was written ({tmp_path / 'no'} was not created)"


def test_a_name_too_long_for_its_staging_name_is_refused_before_the_work(tmp_path: Path) -> None:
    """Found by an audit: a folder name of 238-255 bytes (a file name of 242-255) can be created,
    but its staging name (18 or 14 bytes longer) cannot, so a plan failed after its work and a
    download after the vehicle was heard."""
    limit = os.pathconf(tmp_path, "PC_NAME_MAX")
    check_folder(tmp_path / ("d" * (limit - 18)), ["a.txt"])  # the longest that can be staged
    with pytest.raises(OutputError, match=r"is too long \(\d+ bytes; at most \d+ here.*nothing was written"):
        check_folder(tmp_path / ("d" * (limit - 17)), ["a.txt"])
    check_file(tmp_path / ("f" * (limit - 14)))
    with pytest.raises(OutputError, match="is too long"):
        check_file(tmp_path / ("f" * (limit - 13)))
    with pytest.raises(OutputError, match=r"is too long"):
        check_folder(tmp_path / "new" / ("p" * (limit + 1)) / "out", ["a.txt"])  # a missing part
    assert list(tmp_path.iterdir()) == []


def test_a_folder_that_keeps_what_is_made_in_it_says_its_probe_was_left(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: in an append-only folder (chattr +a) the write probe's folder could be
    made but not removed; the refusal said nothing of the folder it left there."""
    import auvmission.destination

    def refuse(path: object) -> None:
        raise PermissionError(errno.EPERM, "Operation not permitted", str(path))

    monkeypatch.setattr(auvmission.destination.os, "rmdir", refuse)
    with pytest.raises(
        OutputError, match=r"lets a folder be made in it but not removed .* \.auvmission-probe-"
    ):
        check_folder(tmp_path / "out", ["a.txt"])
