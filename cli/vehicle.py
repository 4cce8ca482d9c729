"""The vehicle verbs: upload, download and clear over a MAVLink link (thin layers over the
library's :mod:`auvmission.link`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from auvmission.enums import MissionType
from cli.net import NetCommand
from cli.options import (
    UNTOUCHED,
    DomainError,
    GivenPath,
    emit_json,
    handle_errors,
    json_option,
    link_options,
    note_unused_baud,
    open_link,
    output_pending,
    progress_bar,
)

if TYPE_CHECKING:
    from auvmission.delivery import UploadReport


def upload_mission(
    mission,
    *,
    url: str,
    baud: int,
    signing_key: str | None,
    wait_s: float,
    target_system: int | None,
    target_component: int | None,
    verify: bool,
    only: str | None = None,
) -> UploadReport:
    """:func:`auvmission.delivery.upload_to_vehicle` with a progress bar."""
    from auvmission.delivery import upload_to_vehicle

    note_unused_baud(url, baud)

    with progress_bar("Uploading") as bar:
        report = upload_to_vehicle(
            mission,
            url,
            baud=baud,
            signing_key=signing_key,
            wait_s=wait_s,
            target_system=target_system,
            target_component=target_component,
            verify=verify,
            only=only,
            progress=bar,
            on_vehicle=lambda who: click.echo(f"vehicle: {who} on {url}", err=True),
        )
    return report


def _one_mission_file(ctx: click.Context, param: click.Parameter, value: Path) -> Path:
    """A folder is no mission: a campaign's sorties are sent one at a time, each its own file."""
    if value.is_dir():
        sortie = next(iter(sorted(value.glob("sortie-*/mission.waypoints"))), None)
        hint = f": upload one sortie's mission at a time, such as {sortie}" if sortie else ""
        raise click.BadParameter(f"{value} is a folder, not a mission file{hint}", param_hint="MISSION")
    return value


def _one_type(ctx: click.Context, param: click.Parameter, value: tuple[str, ...]) -> str | None:
    """One ``--only`` type, or None (found by an audit: ``--only mission --only fence`` sent the
    fence alone, the last one given, and said it succeeded)."""
    if len(set(value)) > 1:
        raise click.BadParameter(
            f"give one mission type ({', '.join(value)} were given), or leave --only out to send "
            "everything the file holds",
            param_hint="--only",
        )
    return value[0] if value else None


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=GivenPath(path_type=Path), callback=_one_mission_file)
@link_options
@click.option("--verify", is_flag=True, help="Download what was sent again and compare it item by item.")
@click.option(
    "--only",
    type=click.Choice(MissionType.values()),
    multiple=True,
    callback=_one_type,
    help="Send only this MAVLink mission type (default: everything the file holds).",
)
@json_option
@handle_errors
def upload(
    mission_path: Path,
    url: str,
    baud: int,
    target_system: int | None,
    target_component: int | None,
    signing_key: str | None,
    wait_s: float,
    verify: bool,
    only: str | None,
    as_json: bool,
) -> None:
    """Send MISSION (.waypoints/.txt, .plan or .geojson) to the vehicle: its mission, geofence
    and rally points, each as its own MAVLink mission type."""
    from auvmission.formats import read_mission

    mission = read_mission(mission_path)
    # an interrupt once items go says what the vehicle holds (auvmission.transfer); before, this
    click.get_current_context().meta[UNTOUCHED] = "nothing was sent to the vehicle"
    uploaded = upload_mission(
        mission,
        url=url,
        baud=baud,
        signing_key=signing_key,
        wait_s=wait_s,
        target_system=target_system,
        target_component=target_component,
        verify=verify,
        only=only,
    )
    if as_json:
        emit_json({"file": str(mission_path), **uploaded.to_dict()})
        return
    checked = ", verified item by item" if uploaded.verified else ""
    parts = ", ".join(f"{n} {k}" for k, n in uploaded.by_type.items())
    click.echo(f"uploaded {uploaded.items} items ({parts}) in {uploaded.seconds:.2f} s{checked}")
    if uploaded.note:
        click.echo(f"note: {uploaded.note}", err=True)


@click.command(cls=NetCommand)
@link_options
@click.option(
    "-o", "--output", "out_path", required=True, type=GivenPath(names_file=True, path_type=Path),
    help="Mission file to write (.waypoints, .plan or .geojson).",
)  # fmt: skip
@click.option(
    "--only",
    type=click.Choice(MissionType.values()),
    multiple=True,
    help="Mission types to read (repeatable; default: mission).",
)
@json_option
@handle_errors
def download(
    url: str,
    baud: int,
    target_system: int | None,
    target_component: int | None,
    signing_key: str | None,
    wait_s: float,
    out_path: Path,
    only: tuple[str, ...],
    as_json: bool,
) -> None:
    """Read the vehicle's mission (or its fence, rally points: --only) and write it to a file."""
    from auvmission import destination, formats, outputs
    from auvmission.config import VehicleConfig
    from auvmission.delivery import cruise_speed_mps
    from auvmission.items import DO_JUMP
    from auvmission.wire import mission_parts

    if out_path.suffix.lower() not in formats.MISSION_SUFFIXES:
        raise DomainError(f"{out_path} has an unknown type: use one of {', '.join(formats.MISSION_SUFFIXES)}")
    destination.check_file(out_path)  # before the download, not after it
    kinds = tuple(dict.fromkeys(only))
    if out_path.suffix.lower() in formats.WPL_SUFFIXES and len(kinds) > 1:  # found by an audit: after
        raise DomainError(
            f"a {out_path.suffix} file holds one mission type, not {' and '.join(kinds)}: "
            "download to a .plan or .geojson, or one --only at a time"
        )
    output_pending(out_path)
    link = open_link(url, baud, signing_key, wait_s, target_system, target_component)
    with link, progress_bar("Downloading") as bar:
        mission = link.download_mission(progress=bar, kinds=tuple(dict.fromkeys(only)) or ("mission",))
    speed_mps = cruise_speed_mps(mission, VehicleConfig().speed_mps)
    text = formats.mission_text(mission, out_path.suffix.lower(), cruise_speed_mps=speed_mps)
    outputs.write_file(out_path, text, done=lambda: output_pending(out_path, written=True))
    vehicle = link.vehicle
    ardupilot = vehicle is None or vehicle.ardupilot
    held = mission_parts(mission, ardupilot=ardupilot)  # as the vehicle holds them
    by_type = {kind: len(held.get(kind, [])) for kind in tuple(dict.fromkeys(only)) or ("mission",)}
    total = sum(by_type.values())
    note = ""
    if vehicle is not None and not ardupilot and by_type.get("mission"):
        note = (
            f"{vehicle.describe()} is not ArduPilot: its mission holds no home, so the file's home "
            "line is unset (0, 0) and its item 1 is the vehicle's item 0"
        )
        if any(item.command == DO_JUMP for item in mission.items):
            note += ", so each DO_JUMP's target is one more than on the vehicle"
    if as_json:
        emit_json({"connect": url, "items": total, "by_type": by_type, "file": str(out_path), "note": note})
    else:
        parts = ", ".join(f"{n} {k}" for k, n in by_type.items())
        click.echo(f"downloaded {total} items ({parts}) to {out_path}")
        if note:
            click.echo(f"note: {note}")


@click.command(cls=NetCommand)
@link_options
@json_option
@handle_errors
def clear(
    url: str,
    baud: int,
    target_system: int | None,
    target_component: int | None,
    signing_key: str | None,
    wait_s: float,
    as_json: bool,
) -> None:
    """Clear the vehicle's mission (MISSION_CLEAR_ALL of the mission type; its geofence and rally
    points are left)."""
    link = open_link(url, baud, signing_key, wait_s, target_system, target_component)
    with link:
        click.get_current_context().meta[UNTOUCHED] = (
            "MISSION_CLEAR_ALL may have reached the vehicle: download its mission to see if it was cleared"
        )
        link.clear()
    if as_json:
        emit_json({"connect": url, "cleared": True})
    else:
        # found by an audit: the fence and rally points stay (MISSION_CLEAR_ALL of the mission type)
        click.echo("the vehicle's mission is cleared (its geofence and rally points are left)")


#: The commands of this module, registered on the group by :mod:`cli.main`.
COMMANDS = (upload, download, clear)
