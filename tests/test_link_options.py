"""auvmission.link_options: connection strings, baud rates, waits and signing keys, each refused
with what is valid; an OS error in words."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from auvmission.errors import InputError
from auvmission.limits import MAX_WAIT_S
from auvmission.link_options import check_baud, check_wait, os_reason, parse_url, read_signing_key


@pytest.mark.parametrize(
    ("url", "device", "keywords"),
    [
        ("udpin::14550", "udpin:0.0.0.0:14550", {}),
        ("udpin:0.0.0.0:14550", "udpin:0.0.0.0:14550", {}),
        ("udpout:10.0.0.2:14550", "udpout:10.0.0.2:14550", {}),
        ("udp:10.0.0.2:14550", "udpout:10.0.0.2:14550", {}),
        ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760", {}),
        ("serial:/dev/ttyUSB0", "/dev/ttyUSB0", {"baud": 57600}),
        ("serial:/dev/ttyUSB0:115200", "/dev/ttyUSB0", {"baud": 115200}),
        (" /dev/ttyACM0 ", "/dev/ttyACM0", {"baud": 57600}),
        ("COM3", "COM3", {"baud": 57600}),
    ],
    ids=[
        "udpin-any",
        "udpin",
        "udpout",
        "udp-is-udpout",
        "tcp",
        "serial",
        "serial-baud",
        "device-path",
        "windows",
    ],
)
def test_connection_strings(url: str, device: str, keywords: dict[str, object]) -> None:
    assert parse_url(url) == (device, keywords)


@pytest.mark.parametrize(
    "url",
    [
        "udp:host:0",
        "udp:host:70000",
        "tcp:127.0.0.1:99999",
        "udpin:host",
        "",
        "http://x",
        "serial:/dev/x:fast",
        "/dev/a:b",
        "udpout::14550",  # found by an audit: sent to 0.0.0.0, then "no vehicle heard"
        "tcp::5760",
        "udpout:0.0.0.0:14550",  # found by an audit: accepted, then "no vehicle heard"
        "tcp:0.0.0.0:5760",
        "udpout:0:14550",  # found by an audit: the C library's spellings of 0.0.0.0
        "tcp:0x0:5760",
        "tcp:000.000.000.000:5760",
    ],
)
def test_bad_connection_strings_say_what_is_valid(url: str) -> None:
    with pytest.raises(InputError, match=rf"connection {url!r}"):
        parse_url(url)


def test_baud_and_wait() -> None:
    assert check_baud("115200") == 115200 and check_baud(9600) == 9600
    for bad in ("fast", 0, True, 1.5):
        with pytest.raises(InputError, match="57600 or 115200"):
            check_baud(bad)
    assert check_wait(2) == 2.0 and check_wait(MAX_WAIT_S) == MAX_WAIT_S
    for bad in (0.0, -1.0, math.inf, math.nan, MAX_WAIT_S * 2):
        with pytest.raises(InputError, match="finite number of seconds"):
            check_wait(bad)


def test_a_signing_key_that_names_no_file_or_a_folder_says_so(tmp_path: Path) -> None:
    """Found by an audit: a mistyped key file, or a folder, was answered with the rule alone."""
    with pytest.raises(InputError, match=r"^signing key '.*' is a folder; a signing key is 32 bytes"):
        read_signing_key(str(tmp_path))
    with pytest.raises(
        InputError, match=r"^the signing key given is no file of that name, nor 64 hex"
    ) as caught:
        read_signing_key(str(tmp_path / "mistyped.key"))
    assert "mistyped" not in str(caught.value)  # a key mistyped is not repeated
    with pytest.raises(InputError, match=r"^a signing key is 32 bytes"):
        read_signing_key("00ff")


@pytest.mark.parametrize("value", ["a" * 300, "g" * 300, "x/" * 2100, "k" * 5000])
def test_a_signing_key_past_the_file_systems_name_limits_is_one_line(value: str) -> None:
    """Found by an audit: a value past the file system's name limits raised ENAMETOOLONG from
    Path.is_file and ended as "a bug in auvmission" (a traceback without the last-resort handler),
    its text echoed."""
    with pytest.raises(InputError, match=r"signing key") as caught:
        read_signing_key(value)
    assert value[:40] not in str(caught.value)


def test_signing_keys(tmp_path: Path) -> None:
    raw = bytes(range(32))
    (tmp_path / "raw.key").write_bytes(raw)
    (tmp_path / "hex.key").write_text(raw.hex() + "\n")
    assert read_signing_key(str(tmp_path / "raw.key")) == raw
    assert read_signing_key(str(tmp_path / "hex.key")) == raw
    assert read_signing_key(raw.hex().upper()) == raw
    with pytest.raises(InputError, match="a signing key is 32 bytes"):
        read_signing_key("00ff")


def test_os_reasons_are_words() -> None:
    assert os_reason(ConnectionRefusedError(111, "Connection refused")) == "connection refused"
    assert os_reason(OSError("(25, 'Inappropriate ioctl for device')")) == "inappropriate ioctl for device"
    assert os_reason(ValueError()) == "ValueError"


def test_a_host_name_that_does_not_resolve_is_refused_not_heard_as_a_silent_vehicle() -> None:
    """Found by an audit: udpout:nosuchhost.invalid:14550 waited and said "no vehicle heard"."""
    from auvmission.link_options import parse_url

    with pytest.raises(InputError, match=r"host 'nosuchhost\.invalid' does not resolve"):
        parse_url("udpout:nosuchhost.invalid:14550")  # .invalid never resolves (RFC 2606)
    assert parse_url("udpout:localhost:14550") == ("udpout:localhost:14550", {})
    assert parse_url("udpin::14550") == ("udpin:0.0.0.0:14550", {})


@pytest.mark.parametrize(
    ("host", "why"),
    [
        ("...", "is not a valid host name or address"),
        ("1..2", "is not a valid host name or address"),
        ("192.168.2.300", "does not resolve"),
        ("999.1.1.1", "does not resolve"),
    ],
)
@pytest.mark.parametrize("kind", ["udpout", "udp", "tcp"])
def test_digits_and_dots_that_are_no_address_are_refused_not_sent_to(kind: str, host: str, why: str) -> None:
    """Found by an audit: a host of digits and dots was taken as an address unresolved, so
    ``udpout:...:14550`` failed on an unexpected UnicodeError and ``udpout:192.168.2.300:14550``
    waited 10 s, then said no vehicle was heard."""
    from auvmission.link_options import parse_url

    with pytest.raises(InputError, match=re.escape(f"host {host!r} {why}")):
        parse_url(f"{kind}:{host}:14550")
    assert parse_url(f"{kind}:127.0.0.1:14550")[0].endswith(":127.0.0.1:14550")


@pytest.mark.parametrize("kind", ["file", "folder"])
def test_a_serial_device_that_is_a_file_or_folder_is_refused_before_it_is_opened(
    tmp_path: Path, kind: str
) -> None:
    """Found by an audit: ``--connect serial:/etc/passwd`` opened the file and failed on its
    first write with "cannot send on ...: write"."""
    device = tmp_path / "ttyFAKE"
    device.mkdir() if kind == "folder" else device.write_text("not a port")
    for url in (f"serial:{device}", f"serial:{device}:115200"):
        with pytest.raises(InputError, match=f"is a {kind}, not a serial port"):
            parse_url(url)
    assert parse_url("serial:/dev/null") == ("/dev/null", {"baud": 57600})  # a character device


@pytest.mark.parametrize("retries", [0, -1, 1.5, True])
def test_connect_refuses_retries_that_would_not_wait(retries: object) -> None:
    """Found by an audit: ``connect(retries=0)`` was taken, and a transfer then gave up at the
    first silence of the link (its budget is retries x timeout_s)."""
    from auvmission.link import connect

    with pytest.raises(
        InputError, match=r"^retries (must be a whole number|= .* is outside the whole numbers) >= 1"
    ):
        connect("udpout:127.0.0.1:14599", retries=retries)  # type: ignore[arg-type]
