"""``auvmission <verb>``: plan, evaluate, replay, upload and inspect AUV search missions.

Exit codes: 0 success, 1 bad input, infeasible mission or link failure (``Error: ...`` on
stderr), 2 usage. ``--json`` prints only machine-readable output on stdout; progress bars,
warnings and logs go to stderr.

This module holds the group and registers the commands of :mod:`cli.planning`,
:mod:`cli.evaluation` and :mod:`cli.vehicle` on it; they import :mod:`cli.options`, never this
module.
"""

from __future__ import annotations

import click

from auvmission import __version__
from cli.evaluation import COMMANDS as EVALUATION_COMMANDS
from cli.net import NetGroup
from cli.options import warning_text
from cli.planning import COMMANDS as PLANNING_COMMANDS
from cli.vehicle import COMMANDS as VEHICLE_COMMANDS

__all__ = ["main", "warning_text"]


@click.group(cls=NetGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="auvmission")
def main() -> None:
    """Plan AUV search missions that account for navigation uncertainty, and deliver them
    as MAVLink missions."""


for _command in (*PLANNING_COMMANDS, *EVALUATION_COMMANDS, *VEHICLE_COMMANDS):
    main.add_command(_command)
