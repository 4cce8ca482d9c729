"""The last-resort handler of the command line: a net under every command, not the check.

Every reader and key checks its input where it enters; an exception that still escapes a command
is a bug. The net turns it into one ``Error:`` line naming the command and the exception's type,
exit 1, and removes an output (``-o``) the command had created by then; the
traceback is printed only with ``auvmission --debug <verb>``. Tests switch the net off
(:data:`ENABLED` or ``AUVMISSION_NO_NET=1``) to prove that no input reaches it.
"""

from __future__ import annotations

import os
import shutil
import sys
import traceback
from pathlib import Path
from typing import Any

import click

from cli.streams import quiet_standard_streams, report_stream_full, stream_full

#: The net catches unexpected exceptions (tests set it to ``False`` to see them).
ENABLED = os.environ.get("AUVMISSION_NO_NET", "") in ("", "0")

_DEBUG_KEY = "auvmission.debug"


class UnexpectedError(click.ClickException):
    """An exception the command did not expect: ``Error: ...`` on stderr and exit code 1."""

    exit_code = 1


class BadValue(click.ClickException):
    """An option or argument whose value is wrong (not a number, out of range, a folder where a
    file belongs): bad input, so ``Error: Invalid value for ...`` on one line and exit code 1.

    Click answers it as a usage error (the usage, a hint, then the error; exit 2). Usage stays for
    a command line of the wrong shape: an unknown option, a missing argument.
    """

    exit_code = 1


def _as_bad_input(exc: click.BadParameter) -> click.ClickException:
    """A wrong value as :class:`BadValue`; a missing one stays click's usage error."""
    if isinstance(exc, click.MissingParameter):
        return exc
    return BadValue(" ".join(exc.format_message().split()))


def _outputs(ctx: click.Context) -> list[Path]:
    """The output paths of a command (its ``-o`` folder or file, or ``plan``'s default folder)."""
    paths = [ctx.params[key] for key in ("out_dir", "out_path") if ctx.params.get(key) is not None]
    if ctx.info_name == "plan" and ctx.params.get("out_dir") is None and ctx.params.get("area_path"):
        paths.append(Path(f"{Path(ctx.params['area_path']).stem}-mission"))  # plan's default
    return [Path(p) for p in paths]


def _remove_new(existed: dict[Path, bool]) -> list[str]:
    """Remove each output path that did not exist before the command; what was removed, in words
    (``the folder OUT/ (7 files)``, ``the file OUT.waypoints``).

    Inside an output folder that existed, nothing is touched: the outputs are written as a set
    (:func:`auvmission.outputs.write_files`), which leaves the folder as it was on any failure.
    """
    removed: list[str] = []
    for path, was in existed.items():
        if was:
            continue
        try:
            is_folder = path.is_dir() and not path.is_symlink()
        except OSError:  # found by an audit: a name too long raised here, in the last resort
            continue
        if is_folder:
            files = sum(len(names) for _, _, names in os.walk(path))
            shutil.rmtree(path, ignore_errors=True)
            removed.append(f"the folder {path}/ ({files} file{'s' if files != 1 else ''})")
        elif os.path.lexists(path):
            path.unlink(missing_ok=True)
            removed.append(f"the file {path}")
    return removed


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 200 else text[:197] + "..."


class NetCommand(click.Command):
    """A command whose unexpected exceptions end in one ``Error:`` line (see the module)."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.BadParameter as exc:
            raise _as_bad_input(exc) from None

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return self._invoke(ctx)
        except click.BadParameter as exc:
            raise _as_bad_input(exc) from None

    def _invoke(self, ctx: click.Context) -> Any:
        if not ENABLED:
            return super().invoke(ctx)
        existed = {path: os.path.lexists(path) for path in _outputs(ctx)}
        try:
            return super().invoke(ctx)
        except (click.ClickException, click.exceptions.Exit, click.exceptions.Abort):
            raise
        except BrokenPipeError:
            # the reader of the output went away (``| head``): stop quietly, as Unix tools do; the
            # files written stay (they are written whole), and nothing more goes to the pipe
            quiet_standard_streams()
            raise click.exceptions.Exit(1) from None
        except OSError as exc:
            if not stream_full(exc):  # found by an audit: a full output was called a bug, and
                raise _unexpected(ctx, exc, existed) from None  # a whole plan removed
            report_stream_full(exc)
            raise click.exceptions.Exit(1) from None
        except Exception as exc:
            raise _unexpected(ctx, exc, existed) from None


def _unexpected(ctx: click.Context, exc: Exception, existed: dict[Path, bool]) -> UnexpectedError:
    """The one line of an exception no command expected, after removing the outputs it created."""
    removed = _remove_new(existed)
    debug = bool(ctx.find_root().meta.get(_DEBUG_KEY))
    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    cleaned = f"; removed {', '.join(removed)} it had written" if removed else ""
    hint = "" if debug else "; run `auvmission --debug ...` for the traceback"
    return UnexpectedError(
        f"{ctx.info_name} failed on an unexpected {type(exc).__name__}: {_one_line(exc)} "
        f"(a bug in auvmission: please report it{hint}){cleaned}"
    )


class NetGroup(click.Group):
    """The ``auvmission`` group: a ``--debug`` flag, and every command a :class:`NetCommand`."""

    command_class = NetCommand

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.params.append(
            click.Option(
                ["--debug"],
                is_flag=True,
                help="Print the traceback of an unexpected error (a bug) after its Error: line.",
            )
        )

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        rest = super().parse_args(ctx, args)
        ctx.meta[_DEBUG_KEY] = bool(ctx.params.pop("debug", False))
        return rest
