"""``auvmission <verb>``: plan, evaluate, replay, upload and inspect AUV search missions.

Exit codes: 0 success, 1 bad input, infeasible mission or link failure (``Error: ...`` on
stderr), 2 usage. ``--json`` prints only machine-readable output on stdout; progress bars,
warnings and logs go to stderr.
"""

from __future__ import annotations

import functools
import json
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import click

from auvmission import __version__
from auvmission.errors import AuvMissionError
from cli.net import NetGroup

F = TypeVar("F", bound=Callable[..., Any])


class DomainError(click.ClickException):
    """A user or mission error: ``Error: ...`` on stderr and exit code 1."""

    exit_code = 1


def handle_errors(func: F) -> F:
    """Turn library errors into one-line messages and show library warnings on stderr."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return func(*args, **kwargs)
            except AuvMissionError as exc:
                raise DomainError(str(exc)) from None
            except KeyboardInterrupt:
                raise DomainError("interrupted; nothing more was written") from None
            finally:
                for w in caught:
                    click.echo(f"Warning: {w.message}", err=True)

    return wrapper  # type: ignore[return-value]


@contextmanager
def progress_bar(label: str, *, enabled: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A progress callback ``(done, total)`` drawing a bar on stderr (when it is a terminal)."""
    state: dict[str, Any] = {"bar": None, "done": 0}

    enabled = enabled and sys.stderr.isatty()  # no bar in logs and pipes

    def update(done: int, total: int) -> None:
        if not enabled:
            return
        if state["bar"] is None:
            bar: Any = click.progressbar(length=total, label=label, file=sys.stderr)
            bar.__enter__()
            state["bar"] = bar
        state["bar"].update(done - state["done"])
        state["done"] = done

    try:
        yield update
    finally:
        if state["bar"] is not None:
            state["bar"].__exit__(None, None, None)


def emit_json(data: Any) -> None:
    """Print one strict JSON document (RFC 8259: no NaN or Infinity) on stdout."""
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise DomainError("the result holds a number that is not finite; no JSON was printed") from None
    click.echo(text)


config_option = click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Mission file (TOML); without it the documented defaults are used.",
)
json_option = click.option("--json", "as_json", is_flag=True, help="Machine-readable output on stdout.")


@click.group(cls=NetGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="auvmission")
def main() -> None:
    """Plan AUV search missions that account for navigation uncertainty, and deliver them
    as MAVLink missions."""


from cli import commands  # noqa: E402,F401  (registers the verbs on ``main``)
