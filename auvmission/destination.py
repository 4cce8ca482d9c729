"""Where outputs go: a destination checked before the work, and a failed write in words.

:func:`check_folder` and :func:`check_file` refuse, before a long computation, a destination that
cannot be written (a file where a folder should be, a device, a read-only or forbidden place,
``/proc``...), leaving nothing behind. :func:`reason` says an OS error's cause in words and
:func:`untouched` what a path still holds. The other names are the steps that
:mod:`auvmission.outputs` shares with these checks while it writes (:class:`Unwritable` never
leaves the library). Tests: ``tests/test_destination.py``; the writes in ``tests/test_outputs.py``.
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import stat
from collections.abc import Iterable
from pathlib import Path

from auvmission.errors import OutputError
from auvmission.holding import deliver, signals_held

__all__ = [
    "CAMPAIGN_INDEX",
    "PLAN_MISSION",
    "Unwritable",
    "cannot_create",
    "check_beside_plan",
    "check_campaign_destination",
    "check_file",
    "check_folder",
    "check_names",
    "check_plan_kind",
    "check_target",
    "existing_ancestor",
    "file_staging_name",
    "folder_staging_prefix",
    "is_subfolder",
    "link_followed",
    "make_temp_dir",
    "reason",
    "top_entries",
    "untouched",
]

_REASONS = {
    errno.ENOSPC: "no space left on the device (the disk is full, or out of inodes)",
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


class Unwritable(Exception):
    """A write step failed; the message names the path and the reason.

    Raised by the checks here and by :mod:`auvmission.outputs` while it writes; it never leaves
    the library: :mod:`auvmission.outputs` turns it into an
    :class:`~auvmission.errors.OutputError` that also says what the destination now holds.
    """


def reason(exc: OSError) -> str:
    """The cause of an OS error in words, without its number (``[Errno 28]``)."""
    if exc.errno in _REASONS:
        return _REASONS[exc.errno]
    text = exc.strerror or re.sub(r"^\[(Errno|WinError) -?\d+\]\s*", "", str(exc))
    return text[:1].lower() + text[1:] if text else "unknown error"


_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISREG, "a file"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a named pipe"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    """What a ``st_mode`` is, in words (``a folder``, ``a named pipe``...)."""
    return next((name for test, name in _KINDS if test(mode)), "a special file")


def untouched(path: str | Path) -> str:
    """How to say, later, that ``path`` was left as it is now: ``PATH is as it was before`` or
    ``nothing was written (PATH was not created)``."""
    path = Path(path)
    if os.path.lexists(path):
        return f"{path} is as it was before"
    return f"nothing was written ({path} was not created)"


def existing_ancestor(path: Path, *, shown: Path | None = None) -> Path:
    """``path`` itself when it is an existing folder, else its nearest existing ancestor, which
    must be a folder (:class:`Unwritable` otherwise, naming ``shown``, by default ``path``)."""
    shown = path if shown is None else shown
    here = path
    while True:
        try:
            st = os.stat(here)
        except (FileNotFoundError, NotADirectoryError):
            if here == shown and os.path.lexists(here):
                raise Unwritable(f"cannot write to {shown}: it is a broken symbolic link") from None
            if here.parent == here:
                raise Unwritable(f"cannot write to {shown}: no part of the path exists") from None
            here = here.parent
            continue
        except OSError as exc:
            raise Unwritable(f"cannot write to {shown}: {here}: {reason(exc)}") from None
        if stat.S_ISDIR(st.st_mode):
            return here
        if here == shown:
            raise Unwritable(f"cannot write to {shown}: it is {_kind(st.st_mode)}, not a folder")
        raise Unwritable(f"cannot write to {shown}: {here} is {_kind(st.st_mode)}, not a folder")


def check_target(path: Path, *, folder: bool = False, holds: Iterable[str] = ()) -> None:
    """An existing ``path`` must be a file (or a link) that a new file may replace, or, for a
    ``folder`` of the set, a folder (replaced as a whole) that holds nothing but files of the
    names it will hold (``holds``): anything else in it would be lost with it."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise Unwritable(f"cannot write {path}: {reason(exc)}") from None
    if folder:
        if not stat.S_ISDIR(st.st_mode):
            raise Unwritable(f"cannot write {path}: it is {_kind(st.st_mode)}, not a folder")
        written = set(holds)
        try:
            inside = sorted(os.listdir(path))
        except OSError as exc:
            raise Unwritable(f"cannot write {path}: {reason(exc)}") from None
        for name in inside:  # found by an audit: a re-planned campaign lost a sortie folder's notes
            if name not in written:
                raise Unwritable(
                    f"cannot write {path}: it holds {name}, which this command does not write, and "
                    "the folder is replaced whole: move it out first"
                )
            check_target(path / name)
        return
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise Unwritable(f"cannot write {path}: it is {_kind(st.st_mode)}, not a file")


def _plain(name: str) -> bool:
    return (
        bool(name)
        and not name.startswith(".")
        and not any(sep and sep in name for sep in (os.sep, os.altsep))
    )


def check_names(names: Iterable[str]) -> list[str]:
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


def top_entries(names: Iterable[str]) -> list[str]:
    """The top-level entries (files and folders) of a set of names, in first-seen order."""
    return list(dict.fromkeys(n.split("/")[0] for n in names))


def is_subfolder(entry: str, names: Iterable[str]) -> bool:
    """Whether the top-level ``entry`` of ``names`` is a folder (some name is ``ENTRY/...``)."""
    return any(n.startswith(entry + "/") for n in names)


def make_temp_dir(parent: Path, prefix: str) -> Path:
    """Create a new folder ``PREFIX`` + 8 random hex digits in ``parent`` (never an existing one)."""
    while True:
        path = parent / f"{prefix}{secrets.token_hex(4)}"
        try:
            os.mkdir(path, 0o777)
            return path
        except FileExistsError:
            continue


def cannot_create(parent: Path, target: Path, exc: OSError) -> Unwritable:
    """The failure to report when nothing could be created in ``parent`` for ``target``."""
    if exc.errno == errno.ENOENT:  # the parent exists but takes no entries (/proc)
        return Unwritable(f"cannot write {target}: {parent} does not accept new files")
    return Unwritable(f"cannot write {target}: {reason(exc)}")


def folder_staging_prefix(name: str) -> str:
    """The name a new folder ``name`` is built under, less the 8 random hex digits
    :func:`make_temp_dir` adds: ``.NAME.partial-``."""
    return f".{name}.partial-"


def file_staging_name(name: str) -> str:
    """The name a file ``name`` is written under before it is put in place: ``.NAME.XXXXXXXX.tmp``."""
    return f".{name}.{secrets.token_hex(4)}.tmp"


def _name_max(folder: Path) -> int:
    """The longest name (bytes) the file system of ``folder`` takes (255 where it cannot say)."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def _check_name_length(base: Path, path: Path, *, folder: bool) -> None:
    """Refuse a path whose missing parts (from ``base``, the existing folder) are longer than the
    file system takes, its last part under its staging name (a ``folder`` is built under
    :func:`folder_staging_prefix`, a file written under :func:`file_staging_name`: with a name
    too long for them it would fail after the work)."""
    limit = _name_max(base)
    missing = path.relative_to(base).parts if path != base and path.is_relative_to(base) else ()
    for k, part in enumerate(missing):
        size = len(os.fsencode(part))
        extra = 0
        if k == len(missing) - 1:
            staged = folder_staging_prefix(part) + "0" * 8 if folder else file_staging_name(part)
            extra = len(os.fsencode(staged)) - size
        if size + extra > limit:
            staged = f" here, as it is written under a staging name {extra} bytes longer" if extra else ""
            raise Unwritable(
                f"cannot write {path}: the name {part[:24]!r}... is too long ({size} bytes; at most "
                f"{limit - extra}{staged})"
            )


def _probe(folder: Path, target: Path) -> None:
    """Create and remove a folder in ``folder``: proof that ``target`` can be written there."""
    with signals_held() as caught:
        try:
            made = make_temp_dir(folder, ".auvmission-probe-")
        except OSError as exc:
            raise cannot_create(folder, target, exc) from None
        try:
            os.rmdir(made)
        except OSError as exc:  # found by an audit: an append-only folder; the probe was left unsaid
            raise Unwritable(
                f"cannot write {target}: {folder} lets a folder be made in it but not removed "
                f"({reason(exc)}: an append-only folder?), so no file of it could be replaced; the empty "
                f"folder {made.name} made to find this out could not be removed either"
            ) from None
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
    names = check_names(names)
    try:
        base = existing_ancestor(folder)
        if base == folder:
            for entry in top_entries(names):
                inside = [n.split("/", 1)[1] for n in names if n.startswith(entry + "/")]
                check_target(folder / entry, folder=is_subfolder(entry, names), holds=inside)
        _check_name_length(base, folder, folder=True)
        _probe(base, folder)
    except Unwritable as exc:
        raise OutputError(f"{exc}; nothing was written") from None


#: What marks a folder as a campaign's (its index) or a single plan's (its mission file).
CAMPAIGN_INDEX = "campaign.json"
PLAN_MISSION = "mission.waypoints"


def check_plan_kind(folder: str | Path, names: Iterable[str]) -> list[str]:
    """Refuse to write a plan's files (``names``) into a folder holding another plan's that
    they would mix with: a single plan where a campaign is (``info`` and ``evaluate`` of the
    folder would read the old campaign), or a campaign where a single plan's mission files are.
    Writing the same kind again (the same names) is replacing it, and other files are never
    looked at, but for an earlier campaign's sortie folders that a campaign of fewer sorties
    does not write: they go with the old campaign (found by an audit: a re-planned campaign was
    refused for them only after every block was planned), and are returned for
    :func:`auvmission.outputs.write_files` to remove. Such a folder holding anything a sortie's
    folder does not, or a link, is refused: nothing but the old campaign's own files is removed.

    Raises
    ------
    OutputError
        Naming what the folder holds; nothing was written.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    names = list(names)
    entries = set(top_entries(names))
    if CAMPAIGN_INDEX not in entries:
        if (folder / CAMPAIGN_INDEX).exists():
            _refuse_mixing(folder, f"a campaign ({CAMPAIGN_INDEX})")
        return []
    check_campaign_destination(folder)
    stale = sorted(p.name for p in folder.glob("sortie-*") if p.is_dir() and p.name not in entries)
    earlier = _earlier_sorties(folder)
    # found by an audit: a sortie-02-backup folder was removed with the old campaign; only the
    # old campaign's own sortie-NN folders (by its campaign.json's count) go with it
    foreign = [name for name in stale if name not in earlier]
    if foreign:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        _refuse_mixing(
            folder, f"sortie folders this campaign does not write ({', '.join(foreign[:3])}{more})"
        )
    sortie_files = {n.split("/", 1)[1] for n in names if n.startswith("sortie-") and "/" in n}
    try:
        for name in stale:
            if (folder / name).is_symlink():
                raise Unwritable(
                    f"cannot remove {folder / name}, an earlier campaign's: it is a symbolic link"
                )
            check_target(folder / name, folder=True, holds=sortie_files)
    except Unwritable as exc:
        raise OutputError(f"{exc}; nothing was written") from None
    return stale


def _earlier_sorties(folder: Path) -> set[str]:
    """The sortie folder names of the campaign a folder's campaign.json describes (``sortie-01``
    to its ``sorties`` count; none when there is no such file or it does not say)."""
    from auvmission.errors import InputError
    from auvmission.inputs import load_json, read_text

    try:  # found by an audit: a FIFO hung here, a deep nesting escaped as a RecursionError
        index = load_json(read_text(folder / CAMPAIGN_INDEX, what="campaign file"), source=CAMPAIGN_INDEX)
        count = index.get("sorties") if isinstance(index, dict) else None
    except (InputError, OSError):
        return set()
    if not isinstance(count, int) or isinstance(count, bool) or not 0 < count < 100_000:
        return set()
    return {f"sortie-{k:02d}" for k in range(1, count + 1)}


def check_campaign_destination(
    folder: str | Path, sortie_files: Iterable[str] | None = None, top_files: Iterable[str] = ()
) -> None:
    """Refuse, as soon as a campaign is decided and before its blocks are planned, a folder that
    holds a single plan's mission files (see :func:`check_plan_kind`, which runs again before
    writing, when the campaign's sortie folders are known), a sortie folder holding more than
    the files a sortie's folder holds (``sortie_files``; it is replaced whole), or one of the
    campaign's own files (``top_files``) that is not a file (found by an audit: a FIFO for
    campaign.json was met only after every block was planned)."""
    folder = Path(folder)
    if (folder / PLAN_MISSION).exists():
        _refuse_mixing(folder, f"a single plan's mission files ({PLAN_MISSION})")
    if sortie_files is None or not folder.is_dir():
        return
    holds = list(sortie_files)
    try:
        for name in top_files:
            check_target(folder / name)
        for sortie in sorted(p for p in folder.glob("sortie-*") if p.is_dir() and not p.is_symlink()):
            check_target(sortie, folder=True, holds=holds)
    except Unwritable as exc:
        raise OutputError(f"{exc}; nothing was written") from None


def check_beside_plan(folder: str | Path, names: Iterable[str], plan_names: Iterable[str], who: str) -> None:
    """Refuse to write ``names`` (``who``'s files) into a plan's or campaign's folder where one of
    them would replace a file of the plan's own (``plan_names``): found by an audit, ``evaluate
    -o`` into a plan's folder replaced its certainty.png without a word.

    Raises
    ------
    OutputError
        Naming the file; nothing was written.
    """
    folder = Path(folder)
    if not ((folder / PLAN_MISSION).exists() or (folder / CAMPAIGN_INDEX).exists()):
        return
    ours = set(plan_names)
    for name in names:
        if name in ours and os.path.lexists(folder / name):
            raise OutputError(
                f"{folder} holds a plan, and its {name} is the plan's: this {who} would replace it; "
                "give another folder; nothing was written"
            )


def _refuse_mixing(folder: Path, found: str) -> None:
    raise OutputError(
        f"{folder} holds {found}: the plan's files would mix with them; give another folder, or "
        "remove them; nothing was written"
    )


def link_followed(path: Path) -> Path:
    """The file to write for ``path``: a symbolic link's target (the link stays), the path itself
    otherwise; a link that loops is refused (found by an audit: it was replaced by a file), and
    so is one into a folder that does not exist (a link is followed, not built: no folder is
    made for it)."""
    try:
        if not path.is_symlink():
            return path
        target = Path(os.path.realpath(path))  # a loop is left a link
        looped = target.is_symlink()
    except OSError as exc:  # found by an audit: a name too long (ENAMETOOLONG) raised from here
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}; nothing was written") from None
    if looped:
        raise OutputError(f"cannot write {path}: it is a symbolic link that loops; nothing was written")
    if not target.parent.is_dir():  # found by an audit: the link's missing folder was created
        raise OutputError(
            f"cannot write {path}: it is a symbolic link to {target}, in a folder that does not exist; "
            "nothing was written"
        )
    return target


def check_file(path: str | Path) -> None:
    """Refuse, before any work is done, a file path that cannot be written (see
    :func:`check_folder`); a symbolic link is checked where it points, as it is written there
    (:func:`auvmission.outputs.write_file`)."""
    path = link_followed(Path(path))
    try:
        base = existing_ancestor(path.parent, shown=path)
        if base == path.parent:
            check_target(path)
        _check_name_length(base, path, folder=False)
        _probe(base, path)
    except Unwritable as exc:
        raise OutputError(f"{exc}; nothing was written") from None
