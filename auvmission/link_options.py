"""What a MAVLink link is opened with, checked before it opens: the connection string, the
serial baud rate, the wait for the heartbeat and the signing key; and an OS error in words.

Connection strings:

* ``udpin:HOST:PORT`` listen for the vehicle; ``udpout:HOST:PORT`` send to it (also ``udp:``);
* ``tcp:HOST:PORT`` connect to a TCP server (a simulator, a MAVLink router);
* ``serial:DEVICE[:BAUD]`` or a bare device path (``/dev/ttyUSB0``, ``COM3``) for radios and tethers.

Every refusal is an :class:`~auvmission.errors.InputError` that says what is valid.
:func:`auvmission.link.connect` opens the link. Tests: ``tests/test_link_options.py``, and
``tests/test_arguments.py`` for the command line's arguments.
"""

from __future__ import annotations

import ipaddress
import math
import os
import re
from pathlib import Path

from auvmission.errors import InputError
from auvmission.limits import MAX_BAUD, MAX_WAIT_S

__all__ = ["check_baud", "check_wait", "os_reason", "parse_url", "read_signing_key"]


def os_reason(exc: BaseException) -> str:
    """An error's cause in words, without its number (``[Errno 111] Connection refused`` ->
    ``connection refused``)."""
    text = re.sub(r"\[(Errno|WinError) -?\d+\]\s*", "", getattr(exc, "strerror", None) or str(exc))
    text = re.sub(r"\(-?\d+, '([^']*)'\)", r"\1", text)  # pyserial's "(25, 'Inappropriate ioctl')"
    return text[:1].lower() + text[1:] if text else type(exc).__name__


def check_baud(baud: object, *, where: str = "baud rate") -> int:
    """A serial baud rate: a whole number of bits per second in 1 to :data:`MAX_BAUD`."""
    if isinstance(baud, str):
        if not re.fullmatch(r"\s*\d+\s*", baud):
            raise InputError(f"{where} {baud!r} is not a number: use a rate such as 57600 or 115200")
        baud = int(baud)
    if isinstance(baud, bool) or not isinstance(baud, int) or not 1 <= baud <= MAX_BAUD:
        raise InputError(f"{where} {baud!r} is not valid: use a rate such as 57600 or 115200")
    return baud


def check_wait(wait_s: float) -> float:
    """A heartbeat wait: a finite number of seconds in (0, :data:`MAX_WAIT_S`]."""
    if not (isinstance(wait_s, int | float) and math.isfinite(wait_s) and 0 < wait_s <= MAX_WAIT_S):
        raise InputError(
            f"the wait for the vehicle's heartbeat, {wait_s!r} s, must be a finite number of seconds "
            f"> 0 and at most {MAX_WAIT_S:g}"
        )
    return float(wait_s)


def _check_host(host: str, url: str) -> None:
    """Refuse a host name that does not resolve (it would be heard from as a silent vehicle)."""
    import socket

    try:
        ipaddress.ip_address(host.strip("[]"))
        return  # an address: nothing to resolve
    except ValueError:
        if not host:
            return  # every interface (udpin) or the default

    try:
        socket.getaddrinfo(host, None)
    except UnicodeError:  # an empty or over-long label ("1..2"): not a name at all
        raise InputError(f"connection {url!r}: host {host!r} is not a valid host name or address") from None
    except OSError as exc:
        raise InputError(f"connection {url!r}: host {host!r} does not resolve ({exc.args[-1]})") from None


def _check_serial_device(device: str, url: str) -> None:
    """Refuse a serial device that exists but is no device (a file, a folder): the link would
    be opened and fail on its first write (``serial:/etc/passwd`` said "cannot send on ...:
    write"). A missing one is the link's to report."""
    import os
    import stat

    try:
        mode = os.stat(device).st_mode
    except OSError:
        return
    if not stat.S_ISCHR(mode):
        what = (
            "a folder" if stat.S_ISDIR(mode) else "a file" if stat.S_ISREG(mode) else "not a character device"
        )
        raise InputError(f"connection {url!r}: {device} is {what}, not a serial port")


def _unspecified(host: str) -> bool:
    """Whether a host is the unspecified address (0.0.0.0 or ::): nowhere to send to.

    >>> _unspecified("0.0.0.0"), _unspecified("[::]"), _unspecified("192.168.2.2"), _unspecified("boat")
    (True, True, False, False)
    >>> _unspecified("0"), _unspecified("0x0"), _unspecified("000.000.000.000"), _unspecified("0.0")
    (True, True, True, True)
    """
    import socket

    try:
        return ipaddress.ip_address(host.strip("[]")).is_unspecified
    except ValueError:
        pass
    try:  # the C library's forms of an IPv4 address ("0", "0.0", "0x0"), as a socket reads them
        return socket.inet_aton(host) == bytes(4)  # found by an audit
    except (OSError, ValueError):
        return False


def parse_url(url: str, *, baud: int = 57600) -> tuple[str, dict[str, object]]:
    """The pymavlink device string and keywords for a connection string (see the module doc).

    >>> parse_url("udp:127.0.0.1:14550")
    ('udpout:127.0.0.1:14550', {})
    >>> parse_url("serial:/dev/ttyUSB0:115200")
    ('/dev/ttyUSB0', {'baud': 115200})
    """
    url = url.strip()
    m = re.fullmatch(r"(udpin|udpout|udp|tcp|tcpin):([^:]*):(\d{1,5})", url)
    if m:
        kind, host, port = m.groups()
        if not 0 < int(port) < 65536:
            raise InputError(f"connection {url!r}: port {port} is not in 1-65535")
        kind = {"udp": "udpout"}.get(kind, kind)
        if kind in ("udpout", "tcp") and (not host or _unspecified(host)):  # found by an audit
            raise InputError(
                f"connection {url!r} names no host to send to: give the vehicle's address "
                f"({kind}:HOST:{port}); an empty host or {host or '0.0.0.0'} means every local address, "
                "only with udpin and tcpin"
            )
        _check_host(host, url)
        return f"{kind}:{host or '0.0.0.0'}:{port}", {}
    m = re.fullmatch(r"serial:([^:]+)(?::([^:]*))?", url)
    if m:
        device, rate = m.groups()
        where = f"connection {url!r}: baud rate"
        _check_serial_device(device, url)
        return device, {"baud": check_baud(rate, where=where) if rate is not None else check_baud(baud)}
    if (url.startswith("/dev/") and ":" not in url) or re.fullmatch(r"COM\d+", url, re.IGNORECASE):
        _check_serial_device(url, url)
        return url, {"baud": check_baud(baud)}
    raise InputError(
        f"connection {url!r} is not valid: use udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
        "serial:DEVICE[:BAUD] or a serial device path"
    )


#: A signing key file holds 32 bytes, or 64 hex digits and white space: more is read no further.
_KEY_FILE_MAX = 4096


def read_signing_key(value: str) -> bytes:
    """A 32-byte MAVLink 2 signing key from a file (32 raw bytes or 64 hex digits) or hex."""
    path = Path(value)
    # os.path, not Path: found by an audit, a value past the file system's name limit raised
    # ENAMETOOLONG from Path.is_file (Python 3.11) and ended as "a bug in auvmission"
    is_file, is_dir = os.path.isfile(value), os.path.isdir(value)
    if is_file:
        try:
            with path.open("rb") as f:
                data = f.read(_KEY_FILE_MAX)
        except OSError as exc:
            raise InputError(f"signing key file {str(path)[:80]!r} cannot be read: {exc.strerror}") from None
        text = data.strip()
        if len(data) == 32:
            return data
        value = text.decode("ascii", errors="replace")
    value = value.strip()
    if re.fullmatch(r"[0-9a-fA-F]{64}", value):
        return bytes.fromhex(value)
    rule = "a signing key is 32 bytes: a file holding them (raw or as 64 hex digits), or 64 hex digits"
    # found by an audit: a mistyped key file's name was answered with the rule alone
    if is_dir:
        raise InputError(f"signing key {str(path)[:80]!r} is a folder; {rule}")
    if not is_file and not re.fullmatch(r"[0-9a-fA-F]*", value):
        # the value is not repeated: it may be a key mistyped, which stderr and logs should not hold
        raise InputError(f"the signing key given is no file of that name, nor 64 hex digits; {rule}")
    raise InputError(rule)
