"""auvmission.outputs: a set of files is all there or not there at all, and every write error is
one line naming the path and the reason in words.

The destinations that fail are real where the machine allows it (a small tmpfs that fills up, a
tmpfs remounted read-only: needs root and mount, skipped otherwise) and faked otherwise (os.write
raising ENOSPC, os.mkdir raising EROFS), so each case runs everywhere.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from click.testing import CliRunner

from auvmission import destination, holding
from auvmission.destination import check_file, check_folder
from auvmission.errors import OutputError
from auvmission.formats import read_mission
from auvmission.holding import OutputInterrupted
from auvmission.outputs import write_file, write_files
from auvmission.survey import SURVEY_FILES
from cli.evaluation import EVALUATE_FILES, REPLAY_FILES
from cli.main import main

OLD = {"a.txt": "old a\n", "b.bin": b"old b", "c.json": '{"old": true}\n'}
NEW = {"a.txt": "new a\n", "b.bin": b"new b" * 1000, "c.json": '{"new": true}\n', "d.txt": "new d\n"}
QUICK = "[optimizer]\ncell_m = [25.0, 5.0]\n"


def snapshot(folder: Path) -> dict[str, bytes] | None:
    """Every entry of a folder (hidden ones too) with the bytes of its files; None if absent."""
    if not folder.exists():
        return None
    return {p.name: (p.read_bytes() if p.is_file() else b"<dir>") for p in folder.iterdir()}


def as_bytes(files: dict[str, str | bytes]) -> dict[str, bytes]:
    return {k: v.encode() if isinstance(v, str) else v for k, v in files.items()}


def fail_writes_under(monkeypatch, root: Path, call: int, exc: BaseException) -> None:
    """Make the ``call``-th os.write into a file below ``root`` raise ``exc`` (a disk that fills
    up there, or Ctrl-C at that moment); writes anywhere else go through."""
    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc/self/fd to tell which file a write goes to")
    real = os.write
    count = {"n": 0}
    root_text = str(root.resolve())

    def fake(fd: int, data) -> int:
        try:
            where = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            where = ""
        if where.startswith(root_text):
            count["n"] += 1
            if count["n"] == call:
                raise exc
        return real(fd, data)

    monkeypatch.setattr(os, "write", fake)


def fail_on_call(monkeypatch, module, name: str, call: int, exc: BaseException) -> None:
    """Make ``module.name`` raise ``exc`` on its ``call``-th call (1-based) and on none other."""
    real = getattr(module, name)
    count = {"n": 0}

    def fake(*args, **kwargs):
        count["n"] += 1
        if count["n"] == call:
            raise exc
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, fake)


def enospc() -> OSError:
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


# --- the library ---------------------------------------------------------------------------


def test_a_new_folder_gets_every_file_with_the_usual_permissions(tmp_path: Path) -> None:
    folder = tmp_path / "a" / "b" / "out"
    old_umask = os.umask(0o022)
    try:
        write_files(folder, NEW)
    finally:
        os.umask(old_umask)
    assert snapshot(folder) == as_bytes(NEW)
    assert sorted(p.name for p in folder.parent.iterdir()) == ["out"]  # no staging folder left
    assert (folder / "a.txt").stat().st_mode & 0o777 == 0o644
    assert folder.stat().st_mode & 0o777 == 0o755


def test_an_existing_folder_gets_the_new_set_and_keeps_what_is_not_in_it(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    write_files(folder, OLD)
    (folder / "notes.txt").write_text("mine")
    write_files(folder, NEW)
    assert snapshot(folder) == {**as_bytes(NEW), "notes.txt": b"mine"}


@pytest.mark.parametrize("call", [1, 2, 4], ids=lambda c: f"write-{c}")
@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_a_full_disk_while_staging_leaves_the_folder_as_it_was(
    call: int, existing: bool, tmp_path: Path, monkeypatch
) -> None:
    folder = tmp_path / "deep" / "out"
    if existing:
        write_files(folder, OLD)
    before, parent_before = snapshot(folder), snapshot(tmp_path)
    fail_writes_under(monkeypatch, tmp_path, call, enospc())
    with pytest.raises(OutputError) as info:
        write_files(folder, NEW)
    monkeypatch.undo()
    message = str(info.value)
    assert "no space left on the device" in message and "[Errno" not in message
    assert str(folder) in message
    assert message.endswith(f"{folder} is as it was before" if existing else f"({folder} was not created)")
    assert snapshot(folder) == before and snapshot(tmp_path) == parent_before  # parents removed too


@pytest.mark.parametrize("links", [True, False], ids=["hard-links", "no-hard-links"])
@pytest.mark.parametrize("call", [1, 2, 3, 4], ids=lambda c: f"move-{c}")
def test_a_failed_move_into_an_existing_folder_puts_the_old_files_back(
    call: int, links: bool, tmp_path: Path, monkeypatch
) -> None:
    folder = tmp_path / "out"
    write_files(folder, OLD)
    (folder / "notes.txt").write_text("mine")
    before = snapshot(folder)
    if not links:  # a FAT card: the old file is moved aside instead of linked
        monkeypatch.setattr(os, "link", _no_links)
    fail_on_call(monkeypatch, os, "replace", call, OSError(errno.EIO, os.strerror(errno.EIO)))
    with pytest.raises(OutputError, match=r"input/output error.*is as it was before"):
        write_files(folder, NEW)
    assert snapshot(folder) == before


def _no_links(*args, **kwargs):
    raise OSError(errno.EPERM, os.strerror(errno.EPERM))


def test_when_putting_back_fails_too_the_message_says_where_the_old_files_are(
    tmp_path: Path, monkeypatch
) -> None:
    folder = tmp_path / "out"
    write_files(folder, OLD)
    real = os.replace
    calls = {"n": 0}

    def fake(src, dst):
        calls["n"] += 1
        if calls["n"] >= 3:  # the third move fails, and so does putting the others back
            raise OSError(errno.EIO, os.strerror(errno.EIO))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", fake)
    with pytest.raises(OutputError) as info:
        write_files(folder, NEW)
    monkeypatch.undo()
    message = str(info.value)
    assert "holds a mix of old and new files" in message
    kept = [p for p in folder.iterdir() if p.name.startswith(".auvmission-partial-")]
    assert len(kept) == 1 and str(kept[0] / ".old") in message
    assert (kept[0] / ".old" / "a.txt").read_bytes() == b"old a\n"  # nothing lost


@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_an_interrupt_while_staging_leaves_the_folder_as_it_was(
    existing: bool, tmp_path: Path, monkeypatch
) -> None:
    folder = tmp_path / "out"
    if existing:
        write_files(folder, OLD)
    before, parent_before = snapshot(folder), snapshot(tmp_path)
    fail_writes_under(monkeypatch, tmp_path, 2, KeyboardInterrupt())
    with pytest.raises(OutputInterrupted, match="as it was before" if existing else "was not created"):
        write_files(folder, NEW)
    monkeypatch.undo()
    assert snapshot(folder) == before and snapshot(tmp_path) == parent_before


@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_an_interrupt_while_moving_is_delivered_after_the_set_is_complete(
    existing: bool, tmp_path: Path, monkeypatch
) -> None:
    folder = tmp_path / "out"
    if existing:
        write_files(folder, OLD)
    name = "replace" if existing else "rename"
    real = getattr(os, name)

    def interrupted(src, dst):
        signal.raise_signal(signal.SIGINT)  # Ctrl-C right in the middle of the moves
        return real(src, dst)

    monkeypatch.setattr(os, name, interrupted)
    with pytest.raises(OutputInterrupted, match="is complete"):
        write_files(folder, NEW)
    monkeypatch.undo()
    assert {k: v for k, v in (snapshot(folder) or {}).items() if k in NEW} == as_bytes(NEW)
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def test_signals_are_restored_after_holding_them(tmp_path: Path) -> None:
    before = {s: signal.getsignal(s) for s in holding.HELD_SIGNALS}
    write_files(tmp_path / "out", NEW)
    assert {s: signal.getsignal(s) for s in holding.HELD_SIGNALS} == before


def test_write_file_creates_parents_and_replaces_a_file(tmp_path: Path) -> None:
    path = tmp_path / "x" / "y" / "m.plan"
    write_file(path, "one\n")
    write_file(path, b"two\n")
    assert path.read_bytes() == b"two\n"
    assert sorted(p.name for p in path.parent.iterdir()) == ["m.plan"]


def test_write_file_failure_leaves_nothing_behind(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "x" / "m.plan"
    fail_writes_under(monkeypatch, tmp_path, 1, enospc())
    with pytest.raises(OutputError, match=r"cannot write .*m\.plan: no space left.*nothing was written"):
        write_file(path, "text")
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_write_file_refuses_devices_and_folders(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="/dev/null: it is a character device, not a file"):
        write_file("/dev/null", "x")
    (tmp_path / "d.plan").mkdir()
    with pytest.raises(OutputError, match="it is a folder, not a file"):
        write_file(tmp_path / "d.plan", "x")
    with pytest.raises(OutputError, match="it is a folder, not a file"):
        check_file(tmp_path / "d.plan")


def test_write_file_follows_a_symbolic_link_and_keeps_it(tmp_path: Path) -> None:
    """Found by an audit: a link to /dev/null was replaced by a file (the device refusal went
    round it), and so was a link to a file elsewhere."""
    (tmp_path / "null.plan").symlink_to("/dev/null")
    with pytest.raises(OutputError, match="/dev/null: it is a character device, not a file"):
        write_file(tmp_path / "null.plan", "x")
    with pytest.raises(OutputError, match="/dev/null: it is a character device, not a file"):
        check_file(tmp_path / "null.plan")  # before the work (a download) is done
    assert (tmp_path / "null.plan").is_symlink()
    (tmp_path / "shared").mkdir()
    (tmp_path / "shared" / "m.plan").write_text("old")
    (tmp_path / "m.plan").symlink_to(tmp_path / "shared" / "m.plan")
    write_file(tmp_path / "m.plan", "new")
    assert (tmp_path / "m.plan").is_symlink() and (tmp_path / "shared" / "m.plan").read_text() == "new"
    assert sorted(p.name for p in (tmp_path / "shared").iterdir()) == ["m.plan"]  # no staging file left
    # found by an audit: a link that loops (to itself, or through another) was replaced by a file
    (tmp_path / "self.plan").symlink_to("self.plan")
    (tmp_path / "a.plan").symlink_to("b.plan")
    (tmp_path / "b.plan").symlink_to("a.plan")
    for name in ("self.plan", "a.plan"):
        for write in (lambda p: write_file(p, "x"), check_file):
            with pytest.raises(OutputError, match=f"cannot write .*{name}: it is a symbolic link that loops"):
                write(tmp_path / name)
    assert all((tmp_path / n).is_symlink() for n in ("self.plan", "a.plan", "b.plan"))
    # found by an audit: a dangling link into a folder that does not exist made that folder
    (tmp_path / "far.plan").symlink_to(tmp_path / "missing" / "deeper" / "m.plan")
    for write in (lambda p: write_file(p, "x"), check_file):
        with pytest.raises(
            OutputError, match=r"far\.plan: it is a symbolic link to .*, in a folder that does not"
        ):
            write(tmp_path / "far.plan")
    assert not (tmp_path / "missing").exists() and (tmp_path / "far.plan").is_symlink()
    (tmp_path / "near.plan").symlink_to(tmp_path / "shared" / "new.plan")  # dangling, folder there
    write_file(tmp_path / "near.plan", "made")
    assert (tmp_path / "shared" / "new.plan").read_text() == "made"


def test_names_must_be_plain_file_names(tmp_path: Path) -> None:
    for bad in ("", ".hidden", "a/b/c", "../x", "a/.b", "/x", "a/"):
        with pytest.raises(ValueError, match="plain file name"):
            write_files(tmp_path / "o", {bad: "x"})
    with pytest.raises(ValueError, match="both a file and a folder"):
        write_files(tmp_path / "o", {"a": "x", "a/b": "y"})
    assert not (tmp_path / "o").exists()


def test_sub_folders_are_written_and_replaced_whole(tmp_path: Path) -> None:
    """A campaign's sortie folders: a new folder holds them all; in an existing folder each
    sub-folder is replaced as a whole, so one holding anything the set does not write there (a
    user's notes, an earlier set's file) is refused, and nothing is written (found by an audit:
    a re-planned campaign deleted the notes in a sortie folder)."""
    out = tmp_path / "c"
    write_files(out, {"campaign.json": "1", "sortie-01/a": "x", "sortie-01/b": "y", "sortie-02/a": "z"})
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == [
        "campaign.json",
        "sortie-01/a",
        "sortie-01/b",
        "sortie-02/a",
    ]
    (out / "keep.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"sortie-01: it holds b, which this command does not write"):
        write_files(out, {"campaign.json": "2", "sortie-01/a": "x2"})
    assert (out / "campaign.json").read_text() == "1" and (out / "sortie-01" / "b").read_text() == "y"
    (out / "sortie-01" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"sortie-01: it holds notes.txt, .* move it out first"):
        write_files(out, {"campaign.json": "2", "sortie-01/a": "x2", "sortie-01/b": "y2"})
    (out / "sortie-01" / "notes.txt").unlink()
    (out / "sortie-01" / "b").unlink()
    (out / "sortie-01" / "b").mkdir()
    with pytest.raises(OutputError, match=r"sortie-01/b: it is a folder, not a file"):
        write_files(out, {"campaign.json": "2", "sortie-01/a": "x2", "sortie-01/b": "y2"})
    (out / "sortie-01" / "b").rmdir()
    write_files(out, {"campaign.json": "2", "sortie-01/a": "x2"})
    assert (out / "campaign.json").read_text() == "2"
    assert sorted(p.name for p in (out / "sortie-01").iterdir()) == ["a"]
    assert (out / "sortie-01" / "a").read_text() == "x2"
    assert (out / "sortie-02" / "a").read_text() == "z"  # not in the set: untouched
    assert (out / "keep.txt").read_text() == "mine"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_a_failed_sub_folder_move_puts_every_entry_back(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "c"
    write_files(out, {"campaign.json": "1", "sortie-01/a": "x", "sortie-02/a": "z"})
    real = os.replace
    calls = []

    def failing(src, dst, *args, **kwargs):
        calls.append(dst)
        if str(dst).endswith("sortie-02") and calls.count(dst) == 1:  # the move in, not the undo
            raise OSError(28, "No space left on device")
        return real(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", failing)
    with pytest.raises(OutputError, match=r"sortie-02.*as it was before"):
        write_files(out, {"campaign.json": "2", "sortie-01/a": "x2", "sortie-02/a": "z2"})
    monkeypatch.setattr(os, "replace", real)
    assert (out / "campaign.json").read_text() == "1"
    assert (out / "sortie-01" / "a").read_text() == "x"
    assert (out / "sortie-02" / "a").read_text() == "z"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


# --- what the user sees: one Error: line, the path, the reason, the folder as it was --------


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> dict[str, Path]:
    """A quick mission file and a plan made with it (the input of evaluate and replay)."""
    root = tmp_path_factory.mktemp("quick")
    cfg = root / "quick.toml"
    cfg.write_text(QUICK)
    area = Path(__file__).resolve().parent.parent / "samples" / "reference" / "area.geojson"
    result = CliRunner().invoke(
        main, ["plan", str(area), "--config", str(cfg), "-o", str(root / "plan"), "--no-optimize"]
    )
    assert result.exit_code == 0, result.output
    return {"config": cfg, "area": area, "mission": root / "plan" / "mission.waypoints"}


def command(kind: str, quick: dict[str, Path], out: Path, *extra: str) -> list[str]:
    common = ["--config", str(quick["config"]), "-o", str(out), *extra]
    if kind == "plan":
        return ["plan", str(quick["area"]), "--no-optimize", *common]
    if kind == "evaluate":
        return ["evaluate", str(quick["mission"]), "--area", str(quick["area"]), *common]
    return [
        "replay",
        str(quick["mission"]),
        "--area",
        str(quick["area"]),
        "--runs",
        "50",
        "--workers",
        "1",
        *common,
    ]


FILES = {"plan": SURVEY_FILES, "evaluate": EVALUATE_FILES, "replay": REPLAY_FILES}


def assert_one_error_line(result, *needles: str) -> str:
    assert result.exit_code == 1, result.output
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, result.stderr
    assert "Traceback" not in result.output and "[Errno" not in result.stderr
    assert not [
        line
        for line in result.stderr.splitlines()
        if line and not line.startswith(("Error:", "Warning:", "Note:"))
    ]
    for needle in needles:
        assert needle in errors[0], errors[0]
    return errors[0]


@pytest.fixture
def tmpfs(tmp_path: Path) -> Iterator[Path]:
    """A 1 MB tmpfs (umounted afterwards); skipped where mounting is not permitted."""
    disk = tmp_path / "disk"
    disk.mkdir()
    try:
        mount = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(disk)], capture_output=True
        )
    except OSError:  # no mount program
        pytest.skip("mounting a tmpfs is not possible here")
    if mount.returncode != 0:
        pytest.skip("mounting a tmpfs is not permitted here")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


KINDS = ["plan", "evaluate", "replay"]


@pytest.mark.parametrize("kind", KINDS)
def test_a_small_disk_that_fills_up_leaves_the_old_output_as_it_was(kind: str, quick, tmpfs: Path) -> None:
    out = tmpfs / "out"
    first = CliRunner().invoke(main, command(kind, quick, out))
    assert first.exit_code == 0, first.output
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    size = sum(len(v) for v in before.values())
    disk = os.statvfs(tmpfs)
    (tmpfs / "filler").write_bytes(b"x" * (disk.f_bavail * disk.f_frsize - size // 2))  # room for half a set
    result = CliRunner().invoke(main, command(kind, quick, out))
    assert_one_error_line(result, str(out), "no space left on the device", f"{out} is as it was before")
    assert snapshot(out) == before


@pytest.mark.parametrize("kind", KINDS)
def test_a_full_disk_while_writing_leaves_no_new_folder(
    kind: str, quick, tmp_path: Path, monkeypatch
) -> None:
    out = tmp_path / "new" / "out"
    fail_writes_under(monkeypatch, tmp_path, 2, enospc())
    result = CliRunner().invoke(main, command(kind, quick, out))
    monkeypatch.undo()
    assert_one_error_line(result, str(out), "no space left on the device", f"({out} was not created)")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", KINDS)
def test_a_read_only_mount_is_refused_before_the_work(kind: str, quick, tmpfs: Path) -> None:
    out = tmpfs / "out"
    assert CliRunner().invoke(main, command(kind, quick, out)).exit_code == 0
    before = snapshot(out)
    remount = subprocess.run(["mount", "-o", "remount,ro", str(tmpfs)], capture_output=True)
    if remount.returncode != 0:
        pytest.skip("remounting read-only is not permitted here")
    for target in (out, tmpfs / "new"):
        result = CliRunner().invoke(main, command(kind, quick, target))
        assert_one_error_line(result, str(target), "the file system is read-only", "nothing was written")
    assert snapshot(out) == before and not (tmpfs / "new").exists()


REFUSALS = {errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied"}


@pytest.mark.parametrize("code", sorted(REFUSALS), ids=errno.errorcode.get)
@pytest.mark.parametrize("kind", [*KINDS, "download"])
def test_a_read_only_or_forbidden_folder_faked_is_refused(
    kind: str, code: int, quick, tmp_path: Path, monkeypatch
) -> None:
    """Root ignores permission bits, so EACCES (and EROFS, where mount is not permitted) are
    faked: every folder made below tmp_path is refused."""
    real = os.mkdir

    def refused(path, *args, **kwargs):
        if str(path).startswith(str(tmp_path)):
            raise OSError(code, os.strerror(code))
        return real(path, *args, **kwargs)

    out = tmp_path / ("m.plan" if kind == "download" else "out")
    if kind == "download":
        args = ["download", "--connect", "udpout:127.0.0.1:9", "-o", str(out)]
    else:
        args = command(kind, quick, out)
    monkeypatch.setattr(os, "mkdir", refused)
    result = CliRunner().invoke(main, args)
    monkeypatch.undo()
    assert_one_error_line(result, str(out), REFUSALS[code], "nothing was written")
    assert list(tmp_path.iterdir()) == []


BAD_PLACES = {
    "proc": (lambda tmp: Path("/proc/auvmission-out"), "/proc does not accept new files"),
    "sys": (lambda tmp: Path("/sys/auvmission-out"), "/sys/auvmission-out"),
    "dev-null": (lambda tmp: Path("/dev/null"), "it is a character device, not a folder"),
    "file-as-parent": (lambda tmp: tmp / "afile" / "out", "afile is a file, not a folder"),
    "file-as-folder": (lambda tmp: tmp / "afile", "it is a file, not a folder"),
}


@pytest.mark.parametrize("place", sorted(BAD_PLACES))
@pytest.mark.parametrize("kind", KINDS)
def test_a_bad_place_is_one_error_line(kind: str, place: str, quick, tmp_path: Path) -> None:
    where, reason = BAD_PLACES[place]
    if place in ("sys", "proc") and not Path(f"/{place}/self" if place == "proc" else "/sys/kernel").is_dir():
        pytest.skip(f"no /{place} here")
    (tmp_path / "afile").write_text("a file")
    out = where(tmp_path)
    result = CliRunner().invoke(main, command(kind, quick, out, "--json"))
    assert_one_error_line(result, str(out), reason, "nothing was written")
    assert result.stdout == ""
    assert (tmp_path / "afile").read_text() == "a file"
    assert not Path("/proc/auvmission-out").exists()


@pytest.mark.parametrize("kind", KINDS)
def test_a_folder_in_place_of_an_output_file_is_refused_before_the_work(
    kind: str, quick, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    assert CliRunner().invoke(main, command(kind, quick, out)).exit_code == 0
    victim = out / FILES[kind][-1]
    victim.unlink()
    victim.mkdir()
    before = snapshot(out)
    result = CliRunner().invoke(main, command(kind, quick, out))
    assert_one_error_line(result, str(victim), "it is a folder, not a file", "nothing was written")
    assert snapshot(out) == before


@pytest.mark.parametrize("kind", KINDS)
def test_the_output_set_is_complete_and_valid(kind: str, quick, tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = CliRunner().invoke(main, command(kind, quick, out))
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES[kind])
    assert_valid(out, FILES[kind])


def assert_valid(out: Path, names) -> None:
    """Every file of a set parses (PNG decoded, JSON and mission files read back)."""
    import matplotlib.image

    for name in names:
        path = out / name
        if name.endswith(".png"):
            assert matplotlib.image.imread(path).shape[0] > 10
        elif name.endswith((".json", ".geojson")):
            json.loads(path.read_text())
        if name.endswith((".waypoints", ".plan", ".geojson")):
            assert len(read_mission(path).items) > 5
        if name.endswith(".asc"):
            header = dict(line.split() for line in path.read_text().splitlines()[:6])
            rows = path.read_text().splitlines()[6:]
            assert len(rows) == int(header["nrows"]) and len(rows[-1].split()) == int(header["ncols"])


def test_download_refuses_a_bad_file_before_connecting(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "d.plan").mkdir()
    for out, reason in (
        (tmp_path / "afile" / "m.plan", "afile is a file, not a folder"),
        (Path("/proc/m.plan"), "/proc does not accept new files"),
        (tmp_path, "unknown type"),
    ):
        result = CliRunner().invoke(
            main, ["download", "--connect", "udpout:127.0.0.1:9", "-o", str(out), "--json"]
        )
        assert_one_error_line(result, reason)
        assert result.stdout == ""
    result = CliRunner().invoke(
        main, ["download", "--connect", "udpout:127.0.0.1:9", "-o", str(tmp_path / "d.plan")]
    )
    assert_one_error_line(result, "d.plan: it is a folder, not a file")


def test_convert_refuses_a_bad_output_in_one_line(quick, tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "d.plan").mkdir()
    for out, reason in (
        (tmp_path / "afile" / "m.plan", "afile is a file, not a folder"),
        (Path("/proc/m.plan"), "/proc does not accept new files"),
        (tmp_path / "d.plan", "it is a folder, not a file"),
    ):
        result = CliRunner().invoke(main, ["convert", str(quick["mission"]), str(out)])
        assert_one_error_line(result, str(out), reason)
    assert (tmp_path / "afile").read_text() == "x" and list((tmp_path / "d.plan").iterdir()) == []
    # found by an audit: a trailing slash (a folder meant) wrote a file of that name
    result = CliRunner().invoke(main, ["convert", str(quick["mission"]), f"{tmp_path / 'new.plan'}/"])
    assert_one_error_line(result, "ends with a slash, so it names a folder, not a file")
    assert not (tmp_path / "new.plan").exists()


def test_convert_refuses_to_write_over_the_file_it_converts(quick, tmp_path: Path) -> None:
    """Found by an audit: a .plan converted onto itself lost its survey polygons (the only copy),
    with a warning and exit 0; through a second name (a symbolic link) too."""
    src = tmp_path / "m.waypoints"
    src.write_bytes(quick["mission"].read_bytes())
    (tmp_path / "link.waypoints").symlink_to(src)
    for out in (src, tmp_path / "link.waypoints"):
        result = CliRunner().invoke(main, ["convert", str(src), str(out)])
        assert_one_error_line(result, "is the file being converted: write the conversion to another file")
    assert src.read_bytes() == quick["mission"].read_bytes()


def test_check_folder_leaves_nothing_behind(tmp_path: Path) -> None:
    check_folder(tmp_path / "a" / "b", SURVEY_FILES)
    check_folder(tmp_path, SURVEY_FILES)
    check_file(tmp_path / "x" / "m.plan")
    assert list(tmp_path.iterdir()) == []


def test_reasons_are_words() -> None:
    for code in (errno.ENOSPC, errno.EROFS, errno.EACCES, errno.ECONNREFUSED, errno.EBUSY):
        text = destination.reason(OSError(code, os.strerror(code)))
        assert text and "Errno" not in text and not text[0].isdigit()
    assert destination.reason(OSError("[Errno 5] odd")) == "odd"


def test_a_mount_point_as_the_folder_is_updated_in_place(tmpfs: Path) -> None:
    """An SD card mounted at DIR: the staging folder must be on the card, not beside it."""
    write_files(tmpfs, OLD)
    (tmpfs / "notes.txt").write_text("mine")
    write_files(tmpfs, NEW)
    assert snapshot(tmpfs) == {**as_bytes(NEW), "notes.txt": b"mine"}


def test_the_current_folder_can_be_the_output(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    write_files(Path("."), OLD)
    write_files(Path("."), NEW)
    assert snapshot(tmp_path) == as_bytes(NEW)


@pytest.mark.parametrize("call", [1, 2, 3], ids=lambda c: f"mkdir-{c}")
@pytest.mark.parametrize("one", [False, True], ids=["set", "one-file"])
def test_parents_created_before_a_failure_are_removed(
    call: int, one: bool, tmp_path: Path, monkeypatch
) -> None:
    fail_on_call(monkeypatch, os, "mkdir", call, OSError(errno.EDQUOT, os.strerror(errno.EDQUOT)))
    with pytest.raises(OutputError, match="the disk quota is exhausted"):
        if one:
            write_file(tmp_path / "a" / "b" / "c" / "m.plan", "x")
        else:
            write_files(tmp_path / "a" / "b" / "out", NEW)
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_an_interrupt_says_what_the_output_folder_holds(
    existing: bool, quick, tmp_path: Path, monkeypatch
) -> None:
    import auvmission.campaign
    import auvmission.certainty

    out = tmp_path / "out"
    if existing:
        assert CliRunner().invoke(main, command("plan", quick, out)).exit_code == 0
    before = snapshot(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(auvmission.campaign, "plan_survey", interrupted)  # Ctrl-C while planning
    result = CliRunner().invoke(main, command("plan", quick, out))
    said = f"{out} is as it was before" if existing else f"nothing was written ({out} was not created)"
    assert assert_one_error_line(result) == f"Error: interrupted; {said}"
    assert snapshot(out) == before
    monkeypatch.undo()
    monkeypatch.setattr(auvmission.certainty, "table_text", interrupted)  # after the files are written
    result = CliRunner().invoke(main, command("plan", quick, out))
    assert assert_one_error_line(result) == f"Error: interrupted; {out} is complete; nothing more was written"
    assert sorted(p.name for p in out.iterdir()) == sorted(SURVEY_FILES)


@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_done_is_called_with_interrupts_held(existing: bool, tmp_path: Path) -> None:
    """Whoever reports an interrupt learns that the output is complete before any interrupt
    can be acted on (the CLI's message then says 'complete', never 'as it was')."""
    folder = tmp_path / "out"
    if existing:
        write_files(folder, OLD)
    calls = []

    def done() -> None:
        calls.append(True)
        signal.raise_signal(signal.SIGINT)  # held: nothing is raised inside done

    with pytest.raises(OutputInterrupted, match="is complete"):
        write_files(folder, NEW, done=done)
    assert calls == [True]
    with pytest.raises(OutputInterrupted, match="is complete"):
        write_file(tmp_path / "one.txt", "x", done=done)
    assert calls == [True, True] and (tmp_path / "one.txt").read_text() == "x"


def test_a_plan_and_a_campaign_are_never_mixed_in_one_folder(tmp_path: Path) -> None:
    """Found by an audit: a plan written where a campaign was left both, and `info` read the old
    campaign."""
    from auvmission.destination import check_plan_kind
    from auvmission.errors import OutputError
    from auvmission.survey import SURVEY_FILES

    campaign = ["campaign.json", "campaign.geojson", "certainty.png", "sortie-01/mission.waypoints"]
    folder = tmp_path / "out"
    check_plan_kind(folder, SURVEY_FILES)  # absent: anything goes
    folder.mkdir()
    (folder / "notes.txt").write_text("kept")
    check_plan_kind(folder, SURVEY_FILES)
    check_plan_kind(folder, campaign)
    (folder / "campaign.json").write_text('{"sorties": 2}')
    (folder / "sortie-01").mkdir()
    (folder / "sortie-02").mkdir()
    with pytest.raises(OutputError, match=r"holds a campaign \(campaign.json\)"):
        check_plan_kind(folder, SURVEY_FILES)
    # found by an audit: a campaign of fewer sorties was refused for the earlier one's other
    # sortie folders, after every block was planned; they go with the old campaign
    assert check_plan_kind(folder, campaign) == ["sortie-02"]
    (folder / "sortie-02" / "notes.txt").write_text("mine")
    with pytest.raises(
        OutputError, match=r"sortie-02: it holds notes.txt, which this command does not write"
    ):
        check_plan_kind(folder, campaign)
    (folder / "sortie-02" / "notes.txt").unlink()
    assert check_plan_kind(folder, [*campaign, "sortie-02/mission.waypoints"]) == []  # the same again
    # found by an audit: a sortie-02-backup folder went with the old campaign; only its own
    # sortie-NN folders (by campaign.json's count) do
    (folder / "sortie-02-backup").mkdir()
    with pytest.raises(
        OutputError, match=r"sortie folders this campaign does not write \(sortie-02-backup\)"
    ):
        check_plan_kind(folder, campaign)
    (folder / "sortie-02-backup").rmdir()
    write_files(folder, {"campaign.json": "{}", "sortie-01/mission.waypoints": "new"}, remove=["sortie-02"])
    assert sorted(p.name for p in folder.iterdir()) == ["campaign.json", "notes.txt", "sortie-01"]
    (folder / "sortie-02").mkdir()
    deep = "[" * 200_000 + "]" * 200_000  # found by an audit: escaped as a RecursionError
    for index in ("{}", '{"sorties": 1}', "not json", deep):  # sortie folders of no campaign here are kept
        (folder / "campaign.json").write_text(index)
        with pytest.raises(OutputError, match=r"sortie folders this campaign does not write \(sortie-02"):
            check_plan_kind(folder, campaign)
    (folder / "campaign.json").write_text('{"sorties": 2}')
    (folder / "campaign.json").unlink()
    (folder / "mission.waypoints").write_text("QGC WPL 110\n")
    with pytest.raises(OutputError, match="holds a single plan's mission files"):
        check_plan_kind(folder, [*campaign, "sortie-02/mission.waypoints"])


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes")
def test_a_campaign_index_that_is_no_file_is_refused_before_the_blocks_and_never_read(tmp_path: Path) -> None:
    """Found by an audit: a FIFO named campaign.json hung `plan` after every block was planned."""
    from auvmission.campaign_report import CAMPAIGN_TOP_FILES, SORTIE_FILES
    from auvmission.destination import check_campaign_destination, check_plan_kind
    from auvmission.errors import OutputError

    folder = tmp_path / "out"
    folder.mkdir()
    os.mkfifo(folder / "campaign.json")
    with pytest.raises(OutputError, match=r"campaign.json: it is a named pipe, not a file; nothing"):
        check_campaign_destination(folder, SORTIE_FILES, CAMPAIGN_TOP_FILES)
    # read as no campaign's index (a blocking open would wait here for a writer)
    assert check_plan_kind(folder, ["campaign.json", "sortie-01/mission.waypoints"]) == []


def test_a_campaign_is_refused_before_its_blocks_where_a_single_plan_is(tmp_path: Path) -> None:
    """Found by an audit: a campaign planned every block (26 minutes on the large sample) before
    it found the single plan's files in its folder; it is refused as soon as it is a campaign."""
    from click.testing import CliRunner

    from cli.main import main

    root = Path(__file__).resolve().parent.parent
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "mission.waypoints").write_text("QGC WPL 110\n")
    config = tmp_path / "coarse.toml"
    config.write_text("[optimizer]\ncell_m = [25.0, 5.0]\n[navigation]\ndrift_sigma_mps = 0.002\n")
    args = ["plan", str(root / "samples" / "punta-del-este.csv"), "--no-optimize", "--workers", "1"]
    result = CliRunner().invoke(main, [*args, "--config", str(config), "-o", str(folder)])
    assert result.exit_code == 1, result.output
    assert "holds a single plan's mission files" in result.stderr
    assert "blocks planned" not in result.stderr  # refused before any block
    assert sorted(p.name for p in folder.iterdir()) == ["mission.waypoints"]


def test_a_sortie_folder_holding_other_files_is_refused_before_any_block_is_planned(tmp_path: Path) -> None:
    """Found by an audit: a campaign planned again into its folder replaced each sortie folder
    whole, and a user's notes in one were lost without a word."""
    from auvmission.campaign_report import SORTIE_FILES
    from auvmission.destination import check_campaign_destination

    folder = tmp_path / "out"
    for n in (1, 2):
        (folder / f"sortie-0{n}").mkdir(parents=True)
        for name in SORTIE_FILES:
            (folder / f"sortie-0{n}" / name).write_text("old")
    check_campaign_destination(folder, SORTIE_FILES)  # a campaign's own files: replaced
    (folder / "sortie-02" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"sortie-02: it holds notes.txt, .*; nothing was written$"):
        check_campaign_destination(folder, SORTIE_FILES)
    assert (folder / "sortie-02" / "notes.txt").read_text() == "mine"


def test_stale_sortie_folders_are_all_counted(tmp_path: Path) -> None:
    from auvmission.destination import check_plan_kind

    folder = tmp_path / "out"
    for n in range(1, 7):
        (folder / f"sortie-0{n}").mkdir(parents=True)
    with pytest.raises(OutputError, match=r"\(sortie-03, sortie-04, sortie-05 and 1 more\)"):
        check_plan_kind(
            folder, ["campaign.json", "sortie-01/mission.waypoints", "sortie-02/mission.waypoints"]
        )


def test_evaluate_into_a_plans_folder_does_not_replace_the_plans_picture(tmp_path: Path) -> None:
    """Found by an audit: `evaluate -o DIR` into a plan's folder replaced its certainty.png (the
    plan's map) with its own, without a word; its files go beside other files as before."""
    from click.testing import CliRunner

    from cli.main import main

    root = Path(__file__).resolve().parent.parent
    area = root / "samples" / "reference" / "area.geojson"
    config = tmp_path / "coarse.toml"
    config.write_text("[optimizer]\ncell_m = [25.0, 5.0]\n")
    out = tmp_path / "out"
    planned = CliRunner().invoke(
        main, ["plan", str(area), "--config", str(config), "--no-optimize", "-o", str(out)]
    )
    assert planned.exit_code == 0, planned.output
    picture = (out / "certainty.png").read_bytes()
    args = ["evaluate", str(out / "mission.waypoints"), "--area", str(area), "--config", str(config)]
    refused = CliRunner().invoke(main, [*args, "-o", str(out)])
    assert (
        refused.exit_code == 1
        and "its certainty.png is the plan's: this evaluate would replace it" in refused.output
    )
    assert (out / "certainty.png").read_bytes() == picture and not (out / "certainty.asc").exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert CliRunner().invoke(main, [*args, "-o", str(other)]).exit_code == 0
    assert (other / "certainty.png").exists() and (other / "notes.txt").read_text() == "mine"


def test_an_entry_to_remove_is_put_back_when_a_move_fails(tmp_path: Path, monkeypatch) -> None:
    """``remove`` (an earlier campaign's extra sortie folders) goes with the same moves: when one
    fails, the removed folder is back with the old files."""
    folder = tmp_path / "out"
    write_files(folder, {"campaign.json": "old", "sortie-01/m.txt": "one", "sortie-02/m.txt": "two"})
    real = os.rename

    def failing(src, dst):
        if Path(src).name == "sortie-02":  # moving the old folder out fails
            raise OSError(errno.EIO, os.strerror(errno.EIO))
        return real(src, dst)

    monkeypatch.setattr(os, "rename", failing)
    with pytest.raises(OutputError, match="is as it was before"):
        write_files(folder, {"campaign.json": "new", "sortie-01/m.txt": "ONE"}, remove=["sortie-02"])
    monkeypatch.undo()
    assert (folder / "campaign.json").read_text() == "old" and (
        folder / "sortie-01" / "m.txt"
    ).read_text() == "one"
    assert (folder / "sortie-02" / "m.txt").read_text() == "two"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]
