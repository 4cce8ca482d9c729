"""Outputs that are all there or not there at all.

A command writes a *set* of files: a plan's mission files, report and pictures, an evaluation's
grid and picture, a replay's pictures and report. :func:`write_files` writes such a set into a
folder so that, whatever happens (a write error, a full disk, an interrupt), the folder ends up
either holding every file of the set or exactly as it was before:

* A **new folder** is built as a hidden staging folder beside it (``.NAME.partial-XXXXXXXX``) and
  renamed into place in one step, so it never exists incomplete. Missing parent folders are
  created, and removed again on failure.
* Into an **existing folder** the files are first staged in a hidden folder inside it
  (``.auvmission-partial-XXXXXXXX``: the one place that is sure to be on the folder's own file
  system, even when the folder is a mount point such as an SD card, and writable whenever the
  folder is). Then each file replaces its old version by an atomic rename, one by one. The old
  version is kept in the staging folder (a hard link, so the file never goes missing; a rename
  where the file system has no hard links) until every file is in; when a move fails the files
  already moved are put back. Files of the folder that are not in the set are never touched.
* SIGINT and SIGTERM are held back while files are moved into place or put back, and delivered
  once that is done.

:func:`write_file` writes one file the same way (a temporary file beside it, then a rename).
:func:`~auvmission.destination.check_folder` and :func:`~auvmission.destination.check_file`
refuse a destination before a long computation; :mod:`auvmission.holding` holds the signals.

Every failure is an :class:`~auvmission.errors.OutputError` with a one-line message naming the
path, the reason in words and what the destination now holds; an interrupt that arrives while
files are written raises :class:`~auvmission.holding.OutputInterrupted` (a ``KeyboardInterrupt``)
whose message says the same.

What no program can promise: a power cut or ``kill -9`` during the few renames that move files
into an existing folder can leave a mix of old and new files there, with the staging folder and
the old versions in it.
"""

from __future__ import annotations

import errno
import os
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

from auvmission.destination import (
    Unwritable,
    cannot_create,
    check_names,
    check_target,
    existing_ancestor,
    file_staging_name,
    folder_staging_prefix,
    is_subfolder,
    link_followed,
    make_temp_dir,
    reason,
    top_entries,
)
from auvmission.errors import OutputError
from auvmission.holding import OutputInterrupted, deliver, signals_held

#: The contents of one output file (text is written as UTF-8 with ``\n`` line ends).
Data = str | bytes
__all__ = ["Data", "write_file", "write_files"]


def _write(path: Path, data: Data, *, shown: Path) -> None:
    """Create ``path`` (it must not exist), write ``data`` and flush it to the disk."""
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        try:
            view = memoryview(raw)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        if exc.errno == errno.ENOENT and path.parent.is_dir():  # a folder that takes no files
            raise cannot_create(shown.parent, shown, exc) from None
        raise Unwritable(f"cannot write {shown}: {reason(exc)}") from None


def _fsync_dir(path: Path) -> None:
    """Flush a folder's entries (best effort: not every system can)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _make_parents(folder: Path, base: Path, created: list[Path]) -> None:
    """Create the folders from ``base`` (existing) down to ``folder``, listing each in
    ``created`` as soon as it exists (so that a failure half-way can remove them)."""
    missing = []
    here = folder
    while here != base:
        missing.append(here)
        here = here.parent
    for path in reversed(missing):
        try:
            os.mkdir(path, 0o777)
        except OSError as exc:
            raise cannot_create(path.parent, path, exc) from None
        created.append(path)


def _remove(paths: Iterable[Path]) -> None:
    for path in paths:
        try:
            os.rmdir(path)
        except OSError:
            pass


def _failure(exc: BaseException, state: str, where: Path) -> BaseException | None:
    """The exception to raise for ``exc`` once the destination is back to ``state``."""
    if isinstance(exc, Unwritable):
        return OutputError(f"{exc}; {state}")
    if isinstance(exc, OutputInterrupted):
        return None
    if isinstance(exc, KeyboardInterrupt):
        return OutputInterrupted(state)
    if isinstance(exc, OSError):
        return OutputError(f"cannot write {where}: {reason(exc)}; {state}")
    return None


def _guarded(cleanup: Callable[[], None], state: str, where: Path) -> Callable[[BaseException], None]:
    """An error handler: clean up with signals held, then raise the translated error."""

    def handle(exc: BaseException) -> None:
        if isinstance(exc, OutputError):  # already final (the staging folder is kept on purpose)
            raise exc
        with signals_held() as caught:
            cleanup()
        new = _failure(exc, state, where)
        if isinstance(exc, KeyboardInterrupt) or not caught:
            if new is not None:
                raise new from None
            raise exc
        deliver(caught, state)  # an interrupt during the clean-up: report it
        raise new if new is not None else exc

    return handle


def write_file(path: str | Path, data: Data, *, done: Callable[[], None] | None = None) -> None:
    """Write one file so that it is either complete or as it was (temporary file + rename).

    Missing parent folders are created (and removed again on failure). An existing ``path``
    must be a file: a folder, a device such as ``/dev/null`` or a pipe is refused. A symbolic
    link is followed: the file it points to is written, and the link stays.

    Raises
    ------
    OutputError
        On any write error, with the path and the reason; the file is as it was.
    OutputInterrupted
        On an interrupt before the file was complete; the file is as it was.

    ``done`` is called as soon as the file is in place, with interrupts still held back: whoever
    reports a later interrupt then knows that the file is complete.
    """
    # found by an audit: a link was replaced by a file beside its target; it is written where it
    # points (/dev/null is then refused), and a link that loops is refused
    path = link_followed(Path(path))
    existed = os.path.lexists(path)
    state = f"{path} is as it was before" if existed else "nothing was written"
    created: list[Path] = []
    tmp: list[Path] = []

    def cleanup() -> None:
        for t in tmp:
            try:
                os.unlink(t)
            except OSError:
                pass
        _remove(reversed(created))

    try:
        base = existing_ancestor(path.parent, shown=path)
        if base == path.parent:
            check_target(path)
        with signals_held() as caught:
            _make_parents(path.parent, base, created)
            tmp.append(path.parent / file_staging_name(path.name))
        deliver(caught)
        _write(tmp[0], data, shown=path)
        with signals_held() as caught:
            try:
                os.replace(tmp[0], path)
            except OSError as exc:
                raise Unwritable(f"cannot write {path}: {reason(exc)}") from None
            tmp.clear()
            _fsync_dir(path.parent)
            if done is not None:
                done()
    except BaseException as exc:
        _guarded(cleanup, state, path)(exc)
        raise
    deliver(caught, f"{path} is complete (the interrupt came as it was put in place)")


def write_files(
    folder: str | Path,
    files: Mapping[str, Data],
    *,
    done: Callable[[], None] | None = None,
    remove: Sequence[str] = (),
) -> None:
    """Write a set of files into ``folder``: afterwards it holds all of them, or it is as it was.

    See the module documentation for how (a staging folder, then renames) and for what cannot
    be promised. Files in ``folder`` whose names are not in ``files`` are never touched, but for
    the entries named in ``remove`` (an earlier campaign's sortie folders that this one does not
    write), which go with the same moves: afterwards they are gone, or the folder is as it was.

    Parameters
    ----------
    folder
        The destination; created with its missing parents when absent.
    files
        File name (no folder part) -> contents.
    done
        Called as soon as every file is in place, with interrupts still held back: whoever
        reports a later interrupt then knows that the folder is complete.

    Raises
    ------
    OutputError
        On any write error (permissions, read-only or full disk, a file where a folder should
        be, a folder or device where a file should go...), naming the path and the reason and
        saying what ``folder`` now holds: as it was before, or not created.
    OutputInterrupted
        On an interrupt while files were written; ``folder`` is as it was before. An interrupt
        during the final renames is delivered after them (``folder`` is then complete).
    """
    folder = Path(folder)
    check_names(files)
    try:
        base = existing_ancestor(folder)
    except Unwritable as exc:
        raise OutputError(f"{exc}; nothing was written") from None
    if base == folder:
        _update(folder, files, done, [r for r in remove if r not in top_entries(files)])
    else:
        _create(folder, base, files, done)


def _create(folder: Path, base: Path, files: Mapping[str, Data], done: Callable[[], None] | None) -> None:
    """Build a new folder as a hidden sibling and rename it into place."""
    state = f"nothing was written ({folder} was not created)"
    created: list[Path] = []
    staging: list[Path] = []

    def cleanup() -> None:
        for s in staging:
            shutil.rmtree(s, ignore_errors=True)
        _remove(reversed(created))

    try:
        with signals_held() as caught:
            _make_parents(folder.parent, base, created)
            try:
                staging.append(make_temp_dir(folder.parent, folder_staging_prefix(folder.name)))
            except OSError as exc:
                raise cannot_create(folder.parent, folder, exc) from None
        deliver(caught)
        _write_all(staging[0], folder, files)
        with signals_held() as caught:
            try:
                os.rename(staging[0], folder)
            except OSError as exc:
                raise Unwritable(f"cannot create {folder}: {reason(exc)}") from None
            staging.clear()
            _fsync_dir(folder.parent)
            if done is not None:
                done()
    except BaseException as exc:
        _guarded(cleanup, state, folder)(exc)
        raise
    deliver(caught, f"{folder} is complete (the interrupt came as it was put in place)")


def _update(
    folder: Path, files: Mapping[str, Data], done: Callable[[], None] | None, remove: Sequence[str] = ()
) -> None:
    """Stage the files inside an existing folder, then move them in one by one (and the entries
    to ``remove`` out, into the staging folder's old versions)."""
    state = f"{folder} is as it was before"
    staging: list[Path] = []

    def cleanup() -> None:
        for s in staging:
            shutil.rmtree(s, ignore_errors=True)

    try:
        entries = top_entries(files)
        for entry in entries:
            inside = [n.split("/", 1)[1] for n in files if n.startswith(entry + "/")]
            check_target(folder / entry, folder=is_subfolder(entry, files), holds=inside)
        with signals_held() as caught:
            try:
                staging.append(make_temp_dir(folder, ".auvmission-partial-"))
            except OSError as exc:
                raise cannot_create(folder, folder / next(iter(files), ""), exc) from None
        deliver(caught)
        _write_all(staging[0], folder, files)
        try:
            os.mkdir(staging[0] / ".old")
        except OSError as exc:
            raise Unwritable(f"cannot write to {folder}: {reason(exc)}") from None
        with signals_held() as caught:
            _move_in(folder, staging[0], [*entries, *remove])
            _fsync_dir(folder)
            if done is not None:
                done()
            cleanup()
            staging.clear()
    except BaseException as exc:
        _guarded(cleanup, state, folder)(exc)
        raise
    deliver(caught, f"{folder} is complete (the interrupt came as it was put in place)")


def _write_all(staging: Path, folder: Path, files: Mapping[str, Data]) -> None:
    """Write the set into the staging folder (its sub-folders first) and flush it."""
    subfolders = [e for e in top_entries(files) if is_subfolder(e, files)]
    for sub in subfolders:
        try:
            os.mkdir(staging / sub, 0o777)
        except OSError as exc:
            raise Unwritable(f"cannot write {folder / sub}: {reason(exc)}") from None
    for name, data in files.items():
        _write(staging / name, data, shown=folder / name)
    for sub in subfolders:
        _fsync_dir(staging / sub)
    _fsync_dir(staging)


def _move_in(folder: Path, staging: Path, names: list[str]) -> None:
    """Replace each entry (a file, or a sub-folder as a whole) by its staged version, or move it
    out where none is staged (an entry to remove); on a failure put the old ones back."""
    moved: list[tuple[str, bool]] = []  # (name, an old version existed)
    target = folder
    try:
        for name in names:
            target, old = folder / name, staging / ".old" / name
            had_old = os.path.lexists(target)
            if not os.path.lexists(staging / name):  # an entry to remove: moved out whole
                if had_old:  # (gone already: nothing to move, nor to put back)
                    os.rename(target, old)
                    moved.append((name, True))
                continue
            if had_old:
                if (staging / name).is_dir():  # a folder is moved aside whole (no hard links)
                    os.rename(target, old)
                else:
                    try:
                        os.link(target, old, follow_symlinks=False)
                    except (OSError, NotImplementedError):  # no hard links here (FAT, exFAT)
                        os.rename(target, old)
            moved.append((name, had_old))
            os.replace(staging / name, target)
    except OSError as exc:
        failed = f"cannot write {target}: {reason(exc)}"
        lost = _put_back(folder, staging, moved)
        if lost:
            raise OutputError(
                f"{failed}; putting the old files back failed too ({lost}): {folder} holds a mix "
                f"of old and new files; the old versions of {', '.join(n for n, had in moved if had)} "
                f"are in {staging / '.old'}"
            ) from None
        raise Unwritable(failed) from None


def _put_back(folder: Path, staging: Path, moved: list[tuple[str, bool]]) -> str:
    """Undo the moves; '' on success, else the reason it failed (the staging folder is kept)."""
    for name, had_old in reversed(moved):
        target = folder / name
        try:
            if not os.path.lexists(staging / name) and os.path.isdir(target) and not os.path.islink(target):
                os.rename(target, staging / name)  # the new folder had been moved in: back out
            if had_old:
                os.replace(staging / ".old" / name, target)
            elif not os.path.lexists(staging / name):  # the new file had been moved in
                os.unlink(target)
        except OSError as exc:
            return reason(exc)
    return ""
