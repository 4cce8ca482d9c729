"""What every command shares: error handling, progress, JSON output and the common options.

The command modules (:mod:`cli.planning`, :mod:`cli.evaluation`, :mod:`cli.vehicle`) import
this module; it imports none of them, and :mod:`cli.main` registers their commands on the group:
imports run one way, ``main -> commands -> options -> auvmission``.
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext, redirect_stdout
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from auvmission.errors import AuvMissionError
from auvmission.limits import MAX_BAUD, MAX_WAIT_S
from cli.signals import ignore_further_interrupts

if TYPE_CHECKING:
    from auvmission.campaign_folder import CampaignFolder

F = TypeVar("F", bound=Callable[..., Any])


class DomainError(click.ClickException):
    """A user or mission error: ``Error: ...`` on stderr and exit code 1."""

    exit_code = 1

    def format_message(self) -> str:
        return one_line(super().format_message())


def one_line(text: str) -> str:
    """``text`` on one line: a line break (a file name may hold one) is written ``\\n`` (found by
    an audit: an area file named with a newline made the error two lines)."""
    return text.replace("\r", "\\r").replace("\n", "\\n")


#: ``ctx.meta`` key: what to say of the output when an interrupt comes before it is written
#: (set by :func:`output_pending`).
UNTOUCHED = "auvmission.untouched"


def output_pending(path: Path, *, written: bool = False) -> None:
    """Note that the command will write ``path`` (or, ``written``, has written it), so that an
    interrupt says ``PATH is as it was before``, ``... was not created`` or ``PATH is
    complete``."""
    from auvmission.destination import untouched

    state = f"{path} is complete; nothing more was written" if written else untouched(path)
    click.get_current_context().meta[UNTOUCHED] = state


def handle_errors(func: F) -> F:
    """Turn library errors and interrupts into one-line messages and show library warnings on
    stderr; with ``--json`` anything but :func:`emit_json` that writes to stdout goes to stderr."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        ctx = click.get_current_context()
        ctx.meta["auvmission.stdout"] = sys.stdout
        quiet = redirect_stdout(sys.stderr) if kwargs.get("as_json") else nullcontext()
        interrupted = False
        with warnings.catch_warnings(record=True) as caught, quiet:
            warnings.simplefilter("always")
            try:
                return func(*args, **kwargs)
            except AuvMissionError as exc:
                raise DomainError(str(exc)) from None
            except MemoryError:
                state = ctx.meta.get(UNTOUCHED) or "nothing was written"
                raise DomainError(
                    "out of memory: the work this input asks for does not fit this machine (lines "
                    "closer than the sonar's reach by far, a long random-walk or LBL mission: give a "
                    f"larger spacing_m or cell_m); {state}"
                ) from None
            except KeyboardInterrupt as exc:  # OutputInterrupted says what the output now holds
                ignore_further_interrupts()
                interrupted = True
                state = str(exc) or ctx.meta.get(UNTOUCHED) or "nothing was written"
                raise DomainError(f"interrupted; {state}") from None
            finally:
                shown = set()
                for w in caught:
                    # an import cut short by the interrupt leaves its file to the collector
                    if not (interrupted and issubclass(w.category, ResourceWarning)):
                        text = one_line(warning_text(w))
                        if text not in shown:  # the same warning of two steps (a plan's two projections) once
                            shown.add(text)
                            click.echo(f"Warning: {text}", err=True)

    return wrapper  # type: ignore[return-value]


def warning_text(w: warnings.WarningMessage) -> str:
    """A library warning as the user reads it. A numerical warning (numpy's overflow, division or
    invalid value, which the tests turn into errors) is a bug of ours, and is said so in words,
    with where it happened, instead of numpy's bare 'overflow encountered in multiply'."""
    if issubclass(w.category, RuntimeWarning) and "encountered in" in str(w.message):
        where = f"{Path(w.filename).name}:{w.lineno}"
        return (
            f"a numerical problem inside auvmission ({w.message}, at {where}): the figures may be "
            "wrong; please report it with the command and its input files"
        )
    return str(w.message)


#: Without a terminal, the progress is logged as a line this often (s), from this long on (s).
LOG_EVERY_S = 30.0
LOG_AFTER_S = 5.0


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 90:
        return f"{seconds} s"
    if seconds < 5400:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


@contextmanager
def progress_bar(
    label: str, *, enabled: bool = True, budget: bool = False, stops: str = "once it meets the requirement"
) -> Iterator[Callable[[int, int], None]]:
    """A progress callback ``(done, total)``: a bar with the time left on stderr when it is a
    terminal; otherwise, for long work, a line with the time left every ``LOG_EVERY_S``.

    ``budget``: the total is a budget that the work usually stops short of (the optimizer's
    steps), so the time left is said to be the most it can take, and when it stops short
    (``stops``: "once it meets the requirement", for the time search)."""
    start = time.monotonic()
    state: dict[str, Any] = {"bar": None, "done": 0, "first": None, "logged": -math.inf}

    tty = enabled and sys.stderr.isatty()

    def update(done: int, total: int) -> None:
        if not enabled:
            return
        note_output()  # the work reports itself: no heartbeat needed
        if not tty:
            now = time.monotonic()
            if state["first"] is None:  # the rate is measured from the first report on
                state["first"] = (now, done)
                return
            t0, d0 = state["first"]
            elapsed = now - start
            if d0 < done < total and elapsed >= LOG_AFTER_S and elapsed - state["logged"] >= LOG_EVERY_S:
                state["logged"] = elapsed
                left = (now - t0) * (total - done) / (done - d0)
                if budget:
                    text = f"{done:,} of at most {total:,} steps done, at most about {_duration(left)} left"
                    click.echo(f"{label}: {text} (it stops {stops})", err=True)
                else:
                    click.echo(f"{label}: {done:,} of {total:,} done, about {_duration(left)} left", err=True)
            return
        if state["bar"] is None:
            shown = f"{label} (steps of its budget; it stops {stops})" if budget else label
            bar: Any = click.progressbar(length=total, label=shown, file=sys.stderr, show_eta=True)
            bar.__enter__()
            state["bar"] = bar
            note_output(bar=True)
        state["bar"].update(done - state["done"])
        state["done"] = done

    try:
        yield update
    finally:
        if state["bar"] is not None:
            state["bar"].__exit__(None, None, None)
            note_output(bar=False)


@contextmanager
def heartbeat(label: str) -> Iterator[Callable[[str], None]]:
    """A ``stage(text)`` callback for long work without a progress count (a full map can take
    minutes): a line ``LABEL: still TEXT (ELAPSED)`` on stderr every ``LOG_EVERY_S`` while
    nothing else was printed in that time (:func:`progress_bar` notes its output with
    :func:`note_output`), from ``LOG_AFTER_S`` on; never over a terminal's bar."""
    import threading

    start = time.monotonic()
    doing = [""]  # the stage the work is in
    spoke = [start]  # when the heartbeat last printed
    stop = threading.Event()
    _OUTPUT["last"] = start

    def beat() -> None:
        while not stop.wait(1.0):
            now = time.monotonic()
            quiet = now - max(_OUTPUT["last"], spoke[0])
            if doing[0] and now - start >= LOG_AFTER_S and quiet >= LOG_EVERY_S and not _OUTPUT["bar"]:
                click.echo(f"{label}: still {doing[0]} ({_duration(now - start)} in all)", err=True)
                spoke[0] = now

    def stage(text: str) -> None:
        doing[0] = text

    thread = threading.Thread(target=beat, name="auvmission-heartbeat", daemon=True)
    thread.start()
    try:
        yield stage
    finally:
        stop.set()
        thread.join(timeout=2.0)


#: When :func:`progress_bar` last printed, and whether a terminal bar is drawn (for :func:`heartbeat`).
_OUTPUT: dict[str, float] = {"last": -math.inf, "bar": 0.0}


def note_output(*, bar: bool | None = None) -> None:
    """Note that a progress line was printed now (``bar``: a terminal bar is drawn, or gone)."""
    _OUTPUT["last"] = time.monotonic()
    if bar is not None:
        _OUTPUT["bar"] = 1.0 if bar else 0.0


def _valid_text(data: Any) -> Any:
    """``data`` with each string made valid Unicode: a file name that is not UTF-8 comes in with
    lone surrogates (Python's surrogateescape), which ``json.dumps`` writes as ``\\udcff`` escapes
    that strict parsers refuse (found by an audit); each lone surrogate becomes U+FFFD."""
    if isinstance(data, str):
        return data.encode("utf-16", "surrogatepass").decode("utf-16", "replace")
    if isinstance(data, dict):
        return {_valid_text(k): _valid_text(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_valid_text(v) for v in data]
    return data


def emit_json(data: Any) -> None:
    """Print one strict JSON document (RFC 8259: no NaN or Infinity) on the command's stdout
    (the one :func:`handle_errors` kept)."""
    try:
        text = json.dumps(_valid_text(data), indent=2, allow_nan=False)
    except ValueError:
        raise DomainError("the result holds a number that is not finite; no JSON was printed") from None
    ctx = click.get_current_context(silent=True)
    out = ctx.meta.get("auvmission.stdout") if ctx is not None else None
    click.echo(text, file=out)


#: The longest path and file name (bytes) Linux and macOS file systems take (PATH_MAX with its
#: terminating NUL, NAME_MAX).
MAX_PATH_BYTES = 4096
MAX_NAME_BYTES = 255


class GivenPath(click.Path):
    """``click.Path`` that refuses an empty name: ``-o ""`` (a script's unset variable) would
    otherwise mean the current folder, and a plan would be written over whatever is there."""

    def __init__(self, *args: Any, names_file: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        #: The path names a file to write (a trailing slash is refused; a folder is refused
        #: later, with the other reasons a file cannot be written there).
        self.names_file = names_file

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, str) and value == "":
            self.fail("an empty path: give a file or folder name", param, ctx)
        if isinstance(value, str | os.PathLike):
            # found by an audit: a name past the file system's limit raised ENAMETOOLONG from
            # os.stat (is_dir, is_symlink) deep inside, and a traceback escaped
            raw = os.fsencode(value)
            longest = max((len(part) for part in raw.split(os.fsencode(os.sep))), default=0)
            if len(raw) >= MAX_PATH_BYTES or longest > MAX_NAME_BYTES:
                what = (
                    f"a path of {len(raw):,} bytes (at most {MAX_PATH_BYTES - 1:,})"
                    if len(raw) >= MAX_PATH_BYTES
                    else f"a name of {longest} bytes in it (at most {MAX_NAME_BYTES})"
                )
                shown = os.fsdecode(raw[:40]) + "..."
                self.fail(f"{shown} is too long: {what}", param, ctx)
        if (
            (self.names_file or not self.dir_okay)
            and isinstance(value, str)
            and value.endswith(("/", os.sep))
        ):
            # found by an audit: `-o dir.plan/` wrote a file named dir.plan
            self.fail(f"{value} ends with a slash, so it names a folder, not a file", param, ctx)
        if not self.dir_okay and isinstance(value, str | os.PathLike) and os.path.isdir(value):
            inside = os.path.join(value, "mission.waypoints")
            hint = f" (a plan's folder: give {inside})" if os.path.isfile(inside) else ""
            self.fail(f"{os.fspath(value)} is a folder, not a file{hint}", param, ctx)
        return super().convert(value, param, ctx)


config_option = click.option(
    "--config",
    "config_path",
    type=GivenPath(dir_okay=False, path_type=Path),
    help="Mission file (TOML); without it the documented defaults are used.",
)
json_option = click.option("--json", "as_json", is_flag=True, help="Machine-readable output on stdout.")


BAUD = click.IntRange(1, MAX_BAUD)


def finite(ctx: click.Context, param: click.Parameter, value: float) -> float:
    if value != value:  # NaN passes click's range checks
        raise click.BadParameter("nan is not a number of seconds")
    return value


def check_link_arguments(url: str, baud: int, wait_s: float) -> None:
    """Refuse a bad connection string, baud rate or wait before anything is sent."""
    from auvmission.delivery import check_link_arguments as check

    check(url, baud, wait_s)


area_option = click.option(
    "--area",
    "area_path",
    default=None,
    type=GivenPath(dir_okay=False, path_type=Path),
    help="The survey area the mission should cover (a campaign folder holds its own).",
)

#: A mission file, or a campaign folder (``plan``'s output for an area one sortie cannot hold).
MISSION_OR_CAMPAIGN = GivenPath(path_type=Path)


def output_option(what: str) -> Callable[[F], F]:
    """``-o``/``--output``: the folder a command writes its files to (``out_dir``)."""
    return click.option("-o", "--output", "out_dir", type=GivenPath(path_type=Path), help=what)


def wait_option(what: str) -> Callable[[F], F]:
    """``--wait``: a finite number of seconds to wait for the vehicle's heartbeat."""
    return click.option(
        "--wait",
        "wait_s",
        type=click.FloatRange(0.1, MAX_WAIT_S),
        callback=finite,
        default=10.0,
        show_default=True,
        help=f"{what} (at most {MAX_WAIT_S:g}).",
    )


def link_options(func):
    """--connect and the options every link command shares."""
    options = [
        click.option(
            "--connect",
            "url",
            required=True,
            help="udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, serial:DEVICE[:BAUD] or a device path.",
        ),
        click.option("--baud", type=BAUD, default=57600, show_default=True, help="Serial baud rate."),
        click.option(  # 255 is auvmission's own system id (a ground station's), never a vehicle's
            "--target-system", type=click.IntRange(1, 254), default=None, help="Vehicle system id (1-254)."
        ),
        click.option(
            # 0 is MAV_COMP_ID_ALL, no component's own id: no heartbeat comes from it (found by an
            # audit: accepted, then "no vehicle with component 0 heard")
            "--target-component",
            type=click.IntRange(1, 255),
            default=None,
            help="Vehicle component id.",
        ),
        click.option(
            "--signing-key",
            default=None,
            help="MAVLink 2 signing key: a file (32 bytes, or 64 hex digits) or 64 hex digits.",
        ),
        wait_option("Seconds to wait for the vehicle's heartbeat"),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def note_unused_baud(url: str, baud: int) -> None:
    """Say when a ``--baud`` given on the command line is not the rate the link uses (found by an
    audit: taken without a word with a UDP or TCP link, and under a serial URL's own rate)."""
    ctx = click.get_current_context(silent=True)
    source = ctx.get_parameter_source("baud") if ctx is not None else None
    if source is None or source == click.core.ParameterSource.DEFAULT:
        return
    from auvmission.link_options import parse_url

    _, kwargs = parse_url(url, baud=baud)
    if "baud" not in kwargs:
        click.echo(f"Warning: --baud {baud} is a serial link's rate: {url} does not use it", err=True)
    elif kwargs["baud"] != baud:
        own = kwargs["baud"]
        click.echo(f"Warning: --baud {baud} is not used: {url} gives its own rate, {own}", err=True)


def open_link(
    url: str, baud: int, signing_key: str | None, wait_s: float, system: int | None, component: int | None
):
    """The link to the vehicle (:func:`auvmission.delivery.open_vehicle`), said on stderr."""
    from auvmission.delivery import open_vehicle

    note_unused_baud(url, baud)
    link = open_vehicle(
        url, baud=baud, signing_key=signing_key, wait_s=wait_s, system=system, component=component
    )
    click.echo(f"vehicle: {link.vehicle.describe()} on {url}", err=True)
    return link


def campaign_folder_of(path: Path, config_path: Path | None) -> CampaignFolder | None:
    """The campaign folder at ``path``, or None when ``path`` is a mission file."""
    if not path.is_dir():
        return None
    from auvmission.campaign_folder import is_campaign_dir, read_campaign

    if not is_campaign_dir(path):
        raise click.BadParameter(
            f"{path} is a folder without a campaign.json: give a mission file or a campaign folder",
            param_hint="MISSION",
        )
    from auvmission.config_file import load_config

    return read_campaign(path, config=load_config(config_path) if config_path is not None else None)


def need_area(area_path: Path | None) -> Path:
    """The ``--area`` a mission file needs (a usage error without it)."""
    if area_path is None:
        raise click.UsageError("Missing option '--area' (a mission file needs the area it should cover).")
    return area_path
