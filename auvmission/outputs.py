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
:func:`check_folder` and :func:`check_file` refuse a destination before a long computation.

Every failure is an :class:`~auvmission.errors.OutputError` with a one-line message naming the
path, the reason in words and what the destination now holds; an interrupt that arrives while
files are written raises :class:`OutputInterrupted` (a ``KeyboardInterrupt``) whose message says
the same.

What no program can promise: a power cut or ``kill -9`` during the few renames that move files
into an existing folder can leave a mix of old and new files there, with the staging folder and
the old versions in it.
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import shutil
import signal
import stat
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from auvmission.errors import OutputError

#: The contents of one output file (text is written as UTF-8 with ``\n`` line ends).
Data = str | bytes
__all__ = [
    "HELD_SIGNALS",
    "Data",
    "OutputInterrupted",
    "check_file",
    "check_folder",
    "deliver",
    "reason",
    "signals_held",
    "untouched",
    "write_file",
    "write_files",
]


#: Signals held back while files are moved into place.
HELD_SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)

_REASONS = {
    errno.ENOSPC: "no space left on the device (the disk is full)",
    errno.EDQUOT: "the disk quota is exhausted",
    errno.EROFS: "the file system is read-only",
    errno.EACCES: "permission denied",
    errno.EPERM: "the operation is not permitted there",
    errno.ENOTDIR: "a part of the path is not a folder",
    errno.EISDIR: "it is a folder",
    errno.EIO: "input/output error (is the disk failing or unplugged?)",
    errno.ENAMETOOLONG: "the name is too long",
    errno.EXDEV: "it is on another file system",
    errno.ENXIO: "no such device",
}


class OutputInterrupted(KeyboardInterrupt):
    """An interrupt (SIGINT, or SIGTERM turned into one) that arrived while outputs were written;
    its message says what the destination now holds."""


class _Failed(Exception):
    """A write step failed; the message names the path and the reason (internal)."""


def reason(exc: OSError) -> str:
    """The cause of an OS error in words, without its number (``[Errno 28]``)."""
    if exc.errno in _REASONS:
        return _REASONS[exc.errno]
    text = exc.strerror or re.sub(r"^\[(Errno|WinError) -?\d+\]\s*", "", str(exc))
    return text[:1].lower() + text[1:] if text else "unknown error"


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


# --- signals -------------------------------------------------------------------------------


@contextmanager
def signals_held() -> Iterator[list[int]]:
    """Hold back SIGINT and SIGTERM inside the block; yields the list of signals that arrived.

    Only the main thread can handle signals; elsewhere nothing is held. Pass the list to
    :func:`deliver` after the block.
    """
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def hold(signum: int, frame: object) -> None:
        caught.append(signum)

    previous: dict[int, Any] = {}
    try:
        for s in HELD_SIGNALS:  # one by one, so that an interrupt half-way restores the first
            previous[s] = signal.signal(s, hold)
        yield caught
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)


def deliver(caught: list[int], message: str | None = None) -> None:
    """Act on the first signal held back by :func:`signals_held` as its handler would have.

    A ``KeyboardInterrupt`` the handler raises becomes :class:`OutputInterrupted` with
    ``message`` (when given).
    """
    if not caught:
        return
    signum = caught[0]
    handler = signal.getsignal(signum)
    if callable(handler):
        try:
            handler(signum, None)
        except KeyboardInterrupt:
            if message is None:
                raise
            raise OutputInterrupted(message) from None
    elif handler == signal.SIG_DFL:
        signal.raise_signal(signum)


# --- checks --------------------------------------------------------------------------------


def untouched(path: str | Path) -> str:
    """How to say, later, that ``path`` was left as it is now: ``PATH is as it was before`` or
    ``nothing was written (PATH was not created)``."""
    path = Path(path)
    if os.path.lexists(path):
        return f"{path} is as it was before"
    return f"nothing was written ({path} was not created)"


def _existing_ancestor(path: Path, *, shown: Path | None = None) -> Path:
    """``path`` itself when it is an existing folder, else its nearest existing ancestor, which
    must be a folder (:class:`_Failed` otherwise, naming ``shown``, by default ``path``)."""
    shown = path if shown is None else shown
    here = path
    while True:
        try:
            st = os.stat(here)
        except (FileNotFoundError, NotADirectoryError):
            if here == shown and os.path.lexists(here):
                raise _Failed(f"cannot write to {shown}: it is a broken symbolic link") from None
            if here.parent == here:
                raise _Failed(f"cannot write to {shown}: no part of the path exists") from None
            here = here.parent
            continue
        except OSError as exc:
            raise _Failed(f"cannot write to {shown}: {here}: {reason(exc)}") from None
        if stat.S_ISDIR(st.st_mode):
            return here
        if here == shown:
            raise _Failed(f"cannot write to {shown}: it is {_kind(st.st_mode)}, not a folder")
        raise _Failed(f"cannot write to {shown}: {here} is {_kind(st.st_mode)}, not a folder")


def _check_target(path: Path, *, folder: bool = False) -> None:
    """An existing ``path`` must be a file (or a link) that a new file may replace, or, for a
    ``folder`` of the set, a folder (replaced as a whole)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise _Failed(f"cannot write {path}: {reason(exc)}") from None
    if folder:
        if not stat.S_ISDIR(st.st_mode):
            raise _Failed(f"cannot write {path}: it is {_kind(st.st_mode)}, not a folder")
        return
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise _Failed(f"cannot write {path}: it is {_kind(st.st_mode)}, not a file")


def _plain(name: str) -> bool:
    return (
        bool(name)
        and not name.startswith(".")
        and not any(sep and sep in name for sep in (os.sep, os.altsep))
    )


def _check_names(names: Iterable[str]) -> list[str]:
    """Plain file names, or ``FOLDER/NAME`` (one folder level: a campaign's sortie folders)."""
    names = list(names)
    for name in names:
        parts = name.split("/")
        if len(parts) > 2 or not all(_plain(p) for p in parts):
            raise ValueError(f"output name {name!r} must be a plain file name or FOLDER/NAME")
    if len(set(names)) != len(names):
        raise ValueError("output names must be distinct")
    folders = {n.split("/")[0] for n in names if "/" in n}
    if folders & set(names):
        raise ValueError("an output name is both a file and a folder")
    return names


def _entries(names: Iterable[str]) -> list[str]:
    """The top-level entries (files and folders) of a set of names, in first-seen order."""
    return list(dict.fromkeys(n.split("/")[0] for n in names))


def _is_folder(entry: str, names: Iterable[str]) -> bool:
    return any(n.startswith(entry + "/") for n in names)


def _make_temp_dir(parent: Path, prefix: str) -> Path:
    while True:
        path = parent / f"{prefix}{secrets.token_hex(4)}"
        try:
            os.mkdir(path, 0o777)
            return path
        except FileExistsError:
            continue


def _cannot_create(parent: Path, target: Path, exc: OSError) -> _Failed:
    if exc.errno == errno.ENOENT:  # the parent exists but takes no entries (/proc)
        return _Failed(f"cannot write {target}: {parent} does not accept new files")
    return _Failed(f"cannot write {target}: {reason(exc)}")


def _probe(folder: Path, target: Path) -> None:
    """Create and remove a folder in ``folder``: proof that ``target`` can be written there."""
    with signals_held() as caught:
        try:
            os.rmdir(_make_temp_dir(folder, ".auvmission-probe-"))
        except OSError as exc:
            raise _cannot_create(folder, target, exc) from None
    deliver(caught)


def check_folder(folder: str | Path, names: Iterable[str]) -> None:
    """Refuse, before any work is done, a folder that the files ``names`` cannot be written to.

    Raises
    ------
    OutputError
        The folder is a file or a device, a part of its path is a file, one of ``names`` in it
        is a folder or a device, or nothing can be created there (read-only, permissions,
        ``/proc``...). Nothing is left behind.
    """
    folder = Path(folder)
    names = _check_names(names)
    try:
        base = _existing_ancestor(folder)
        if base == folder:
            for entry in _entries(names):
                _check_target(folder / entry, folder=_is_folder(entry, names))
        _probe(base, folder)
    except _Failed as exc:
        raise OutputError(f"{exc}; nothing was written") from None


def check_file(path: str | Path) -> None:
    """Refuse, before any work is done, a file path that cannot be written (see
    :func:`check_folder`)."""
    path = Path(path)
    try:
        base = _existing_ancestor(path.parent, shown=path)
        if base == path.parent:
            _check_target(path)
        _probe(base, path)
    except _Failed as exc:
        raise OutputError(f"{exc}; nothing was written") from None


# --- writing -------------------------------------------------------------------------------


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
            raise _cannot_create(shown.parent, shown, exc) from None
        raise _Failed(f"cannot write {shown}: {reason(exc)}") from None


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
            raise _cannot_create(path.parent, path, exc) from None
        created.append(path)


def _remove(paths: Iterable[Path]) -> None:
    for path in paths:
        try:
            os.rmdir(path)
        except OSError:
            pass


def _failure(exc: BaseException, state: str, where: Path) -> BaseException | None:
    """The exception to raise for ``exc`` once the destination is back to ``state``."""
    if isinstance(exc, _Failed):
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
    must be a file: a folder, a device such as ``/dev/null`` or a pipe is refused.

    Raises
    ------
    OutputError
        On any write error, with the path and the reason; the file is as it was.
    OutputInterrupted
        On an interrupt before the file was complete; the file is as it was.

    ``done`` is called as soon as the file is in place, with interrupts still held back: whoever
    reports a later interrupt then knows that the file is complete.
    """
    path = Path(path)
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
        base = _existing_ancestor(path.parent, shown=path)
        if base == path.parent:
            _check_target(path)
        with signals_held() as caught:
            _make_parents(path.parent, base, created)
            tmp.append(path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp")
        deliver(caught)
        _write(tmp[0], data, shown=path)
        with signals_held() as caught:
            try:
                os.replace(tmp[0], path)
            except OSError as exc:
                raise _Failed(f"cannot write {path}: {reason(exc)}") from None
            tmp.clear()
            _fsync_dir(path.parent)
            if done is not None:
                done()
    except BaseException as exc:
        _guarded(cleanup, state, path)(exc)
        raise
    deliver(caught, f"{path} is complete (the interrupt came as it was put in place)")


def write_files(
    folder: str | Path, files: Mapping[str, Data], *, done: Callable[[], None] | None = None
) -> None:
    """Write a set of files into ``folder``: afterwards it holds all of them, or it is as it was.

    See the module documentation for how (a staging folder, then renames) and for what cannot
    be promised. Files in ``folder`` whose names are not in ``files`` are never touched.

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
    _check_names(files)
    try:
        base = _existing_ancestor(folder)
    except _Failed as exc:
        raise OutputError(f"{exc}; nothing was written") from None
    if base == folder:
        _update(folder, files, done)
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
                staging.append(_make_temp_dir(folder.parent, f".{folder.name}.partial-"))
            except OSError as exc:
                raise _cannot_create(folder.parent, folder, exc) from None
        deliver(caught)
        _write_all(staging[0], folder, files)
        with signals_held() as caught:
            try:
                os.rename(staging[0], folder)
            except OSError as exc:
                raise _Failed(f"cannot create {folder}: {reason(exc)}") from None
            staging.clear()
            _fsync_dir(folder.parent)
            if done is not None:
                done()
    except BaseException as exc:
        _guarded(cleanup, state, folder)(exc)
        raise
    deliver(caught, f"{folder} is complete (the interrupt came as it was put in place)")


def _update(folder: Path, files: Mapping[str, Data], done: Callable[[], None] | None) -> None:
    """Stage the files inside an existing folder, then move them in one by one."""
    state = f"{folder} is as it was before"
    staging: list[Path] = []

    def cleanup() -> None:
        for s in staging:
            shutil.rmtree(s, ignore_errors=True)

    try:
        entries = _entries(files)
        for entry in entries:
            _check_target(folder / entry, folder=_is_folder(entry, files))
        with signals_held() as caught:
            try:
                staging.append(_make_temp_dir(folder, ".auvmission-partial-"))
            except OSError as exc:
                raise _cannot_create(folder, folder / next(iter(files), ""), exc) from None
        deliver(caught)
        _write_all(staging[0], folder, files)
        try:
            os.mkdir(staging[0] / ".old")
        except OSError as exc:
            raise _Failed(f"cannot write to {folder}: {reason(exc)}") from None
        with signals_held() as caught:
            _move_in(folder, staging[0], entries)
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
    subfolders = [e for e in _entries(files) if _is_folder(e, files)]
    for sub in subfolders:
        try:
            os.mkdir(staging / sub, 0o777)
        except OSError as exc:
            raise _Failed(f"cannot write {folder / sub}: {reason(exc)}") from None
    for name, data in files.items():
        _write(staging / name, data, shown=folder / name)
    for sub in subfolders:
        _fsync_dir(staging / sub)
    _fsync_dir(staging)


def _move_in(folder: Path, staging: Path, names: list[str]) -> None:
    """Replace each entry (a file, or a sub-folder as a whole) by its staged version; on a
    failure put the old ones back."""
    moved: list[tuple[str, bool]] = []  # (name, an old version existed)
    target = folder
    try:
        for name in names:
            target, old = folder / name, staging / ".old" / name
            had_old = os.path.lexists(target)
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
        raise _Failed(failed) from None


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
