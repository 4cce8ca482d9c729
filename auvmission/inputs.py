"""Reading a user's input file: one place that checks what every reader must.

:func:`read_text` refuses what is not a regular file (a FIFO would block the reader for ever, a
directory or a device is no input), a file larger than ``MAX_INPUT_BYTES`` and text that is not
UTF-8, naming the file; :func:`load_json` bounds the nesting depth (deep JSON exhausts Python's
recursion) and refuses the non-standard constants ``NaN`` and ``Infinity``. Every reader of
areas, mission files, bathymetry and missions should read through them.
"""

from __future__ import annotations

import csv
import json
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from auvmission.errors import InputError
from auvmission.limits import MAX_INPUT_BYTES, MAX_JSON_DEPTH

__all__ = [
    "check_path",
    "json_depth",
    "load_json",
    "plain_parse_error",
    "read_bytes",
    "read_csv_rows",
    "read_text",
]

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def check_path(path: str | Path, *, what: str) -> Path:
    """The path as a :class:`~pathlib.Path`, refusing one the system cannot name (a NUL byte)."""
    text = os.fspath(path)
    if "\0" in text:
        raise InputError(f"{what} path {text!r} holds a NUL byte")
    return Path(text)


def read_bytes(path: str | Path, *, what: str, max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The content of a regular file of at most ``max_bytes`` bytes.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for messages (``"area file"``, ``"mission file"``...).
    max_bytes
        The largest size accepted.

    Raises
    ------
    InputError
        When the file cannot be opened, is not a regular file or is too large.
    """
    path = check_path(path, what=what)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it does nothing to a regular file.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
            raise InputError(f"{what} {path} is {kind}, not a regular file")
        size = os.fstat(fd).st_size
        if size > max_bytes:
            raise InputError(f"{what} {path} is {size:,} bytes, more than the limit of {max_bytes:,}")
        with os.fdopen(fd, "rb", closefd=False) as handle:
            data = handle.read(size + 1)  # one byte more shows a file that grew past its size
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > size:
        raise InputError(f"{what} {path} changed while it was read")
    return data


def read_text(path: str | Path, *, what: str, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text (a leading byte-order mark dropped) of a regular file; see :func:`read_bytes`.

    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> read_text(folder, what="area file")
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: area file ... is a directory, not a regular file
    """
    data = read_bytes(path, what=what, max_bytes=max_bytes)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(
            f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); save it as UTF-8"
        ) from None


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


#: Characters :func:`json_depth` scans at a time, and the brackets it counts.
_DEPTH_CHUNK = 1 << 22
_OPENERS = (ord("["), ord("{"))
_CLOSERS = (ord("]"), ord("}"))


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON text (strings ignored).

    >>> json_depth('{"a": [[1, 2], "]]]"]}')
    3
    """
    bare = _JSON_STRING.sub("", text).encode("utf-8", "replace")
    import numpy as np  # here, not at the top: the CLI starts without numpy

    codes = np.frombuffer(bare, np.uint8)
    # in chunks (found by an audit: 16 bytes a character, 1.1 GB for a 57 MB file of empty arrays)
    depth = deepest = 0
    for start in range(0, len(codes), _DEPTH_CHUNK):
        part = codes[start : start + _DEPTH_CHUNK]
        step = np.isin(part, _OPENERS).astype(np.int8) - np.isin(part, _CLOSERS).astype(np.int8)
        run = np.cumsum(step, dtype=np.int64) + depth
        deepest, depth = max(deepest, int(run.max())), int(run[-1])
    return deepest


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def load_json(text: str, *, source: str, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Parse JSON text, refusing nesting deeper than ``max_depth`` and ``NaN``/``Infinity``.

    >>> load_json('[1, NaN]', source="x.json")
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: x.json is not valid JSON: NaN is not a JSON number
    """
    depth = json_depth(text)
    if depth > max_depth:
        raise InputError(
            f"{source} nests arrays and objects {depth} deep, more than the limit of {max_depth}"
        )
    try:
        return json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except (ValueError, RecursionError) as exc:  # huge integers, NaN, a depth the scan missed
        raise InputError(f"{source} is not valid JSON: {plain_parse_error(exc)}") from None


def plain_parse_error(exc: BaseException) -> str:
    """A parser's error in the reader's words, not Python's (a number of thousands of digits, a
    nesting too deep to follow).

    >>> plain_parse_error(RecursionError("maximum recursion depth exceeded"))
    'it nests too deep to read'
    """
    if isinstance(exc, RecursionError):
        return "it nests too deep to read"
    text = str(exc)
    if "Exceeds the limit" in text and "digits" in text:
        return "a number has more than 4,300 digits"
    return text


def read_csv_rows(lines: list[str], source: str) -> Iterator[tuple[int, list[str]]]:
    """The rows of CSV lines, numbered from 1; a line the csv module refuses (a cell past its
    size limit, a quote left open) is one InputError naming it."""
    reader = csv.reader(lines)
    row_no = 0
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise InputError(f"{source}, line {reader.line_num}: not a CSV row ({exc})") from None
        row_no = reader.line_num
        yield row_no, row
