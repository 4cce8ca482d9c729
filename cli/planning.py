"""The planning verbs: plan, info and convert (thin layers over the library)."""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import click

# Only light modules at the top: ``auvmission --help``, ``info`` and ``check`` must not wait for
# scipy, matplotlib or pymavlink; each command imports the library modules it uses.
from auvmission.config_file import load_config

if TYPE_CHECKING:
    from auvmission.area import Area
    from auvmission.campaign import Campaign
    from auvmission.config import MissionConfig
    from auvmission.findings import Finding
    from auvmission.mission_info import CampaignInfo, MissionInfo
    from auvmission.replay import AlongTrackExposure
    from auvmission.summaries import Feasibility
    from auvmission.survey import Survey
from cli.net import NetCommand
from cli.options import (
    BAUD,
    MISSION_OR_CAMPAIGN,
    DomainError,
    GivenPath,
    campaign_folder_of,
    check_link_arguments,
    config_option,
    emit_json,
    handle_errors,
    heartbeat,
    json_option,
    note_output,
    output_option,
    output_pending,
    progress_bar,
    wait_option,
)


@click.command(cls=NetCommand)
@click.argument("area_path", metavar="AREA", type=GivenPath(dir_okay=False, path_type=Path))
@config_option
@output_option("Output folder (default ./<area stem>-mission/); written all together or left as it was.")
@click.option(
    "--no-optimize",
    is_flag=True,
    help="Skip the spacing optimizer: uniform spacing with greedy, redistributed surfacings.",
)
@click.option(
    "--strict",
    is_flag=True,
    help="Exit 1 and write nothing when the plan falls short of the requirement or the budget, "
    "or meets it on its map only (not over the area, or without the margin a replay needs).",
)
@click.option(
    "--upload",
    "upload_url",
    default=None,
    help="After writing, upload and verify the mission over this connection (see `upload --help`).",
)
@click.option("--baud", type=BAUD, default=57600, show_default=True, help="Serial baud rate for --upload.")
@click.option("--signing-key", default=None, help="MAVLink 2 signing key for --upload.")
@click.option(  # found by an audit: of two vehicles on one link, plan --upload could not choose
    "--target-system",
    type=click.IntRange(1, 254),
    default=None,
    help="--upload: the vehicle's system id (1-254), when the link carries more than one.",
)
@wait_option("--upload: seconds to wait for the vehicle's heartbeat")
@click.option(
    "--workers",
    type=click.IntRange(1, 1024),
    default=None,
    help="A campaign's blocks: local Dask worker processes (default: every core).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="A campaign's blocks: plan them on this dask.distributed scheduler (tcp://HOST:PORT).",
)
@json_option
@handle_errors
def plan(
    area_path: Path,
    config_path: Path | None,
    out_dir: Path | None,
    no_optimize: bool,
    strict: bool,
    upload_url: str | None,
    baud: int,
    signing_key: str | None,
    target_system: int | None,
    wait_s: float,
    workers: int | None,
    scheduler: str | None,
    as_json: bool,
) -> None:
    """Plan a survey of AREA and write mission.waypoints, mission.plan, mission.geojson,
    mission.kml, report.json, certainty.png and sigma.png (paper section 4.2: surfacings, then
    simulated annealing over the spacings).

    An area one sortie cannot hold (endurance or battery less the reserve, mission items) is
    planned as a campaign: campaign.json, campaign.geojson, certainty.png and a folder of
    mission files per sortie."""
    from auvmission import destination
    from auvmission.area import read_area
    from auvmission.campaign import Campaign
    from auvmission.certainty import table_text
    from auvmission.survey import SURVEY_FILES, write_survey

    config = load_config(config_path)
    area = read_area(area_path)
    out_dir = out_dir or Path(f"{area_path.stem}-mission")
    destination.check_folder(out_dir, SURVEY_FILES)  # before the work, not after it
    output_pending(out_dir)
    if upload_url is not None:
        check_link_arguments(upload_url, baud, wait_s)
        if signing_key is not None:  # found by an audit: refused only after the plan was written
            from auvmission.link_options import read_signing_key

            read_signing_key(signing_key)
    elif signing_key is not None:
        raise DomainError("--signing-key signs the --upload; without --upload nothing is sent")
    else:
        _refuse_link_options_without_upload()
    if scheduler is not None:
        _check_scheduler(scheduler)
        if workers is not None:  # found by an audit: taken without a word, and unused
            raise DomainError(
                "--workers sets the local processes that plan a campaign's blocks; with --scheduler "
                "the cluster's workers plan them: give one of the two"
            )

    planned = _plan_with_progress(
        area, config, out_dir, optimize=not no_optimize, scheduler=scheduler, workers=workers
    )
    if isinstance(planned, Campaign):
        _finish_campaign(planned, out_dir, strict=strict, upload_url=upload_url, as_json=as_json)
        return
    _unused_campaign_options(scheduler, workers)
    _refuse_broken_rules(planned.findings, config.vehicle.profile)
    if strict and not planned.met:
        raise DomainError(f"the plan falls short of its requirement: {planned.shortfall}; nothing written")
    if strict and planned.caveat:  # --strict writes only a plan that keeps its margin too
        raise DomainError(f"{planned.caveat}; --strict: nothing written")
    destination.check_plan_kind(out_dir, SURVEY_FILES)
    write_survey(planned, out_dir, done=lambda: output_pending(out_dir, written=True))
    _launch_note(config)
    _along_track_note(planned.along_track)
    if not planned.met:
        which = "the best plan found" if not no_optimize else "the plan (not optimized: --no-optimize)"
        click.echo(f"Warning: {which} falls short: {planned.shortfall}", err=True)
    if not as_json:
        if planned.initial is not None:
            click.echo("Before optimization (table 1):")
            click.echo(table_text(planned.initial))
        click.echo("Planned mission (table 2):")
        click.echo(table_text(planned.certainty))
        click.echo(_baseline_text(planned))
    uploaded = None
    if upload_url is not None:
        if not planned.met:
            raise DomainError(
                "not uploading: the plan falls short of its requirement (files are written for review)"
            )
        from auvmission.errors import AuvMissionError
        from auvmission.holding import OutputInterrupted
        from cli.vehicle import upload_mission

        try:
            uploaded = upload_mission(
                planned.mission,
                url=upload_url,
                baud=baud,
                signing_key=signing_key,
                wait_s=wait_s,
                target_system=target_system,
                target_component=None,
                verify=True,
            )
        except AuvMissionError as exc:  # the plan is written: say so, and how to send it later
            raise DomainError(
                f"{exc} (the plan's files are written in {out_dir}/: send them with `auvmission upload`)"
            ) from None
        except OutputInterrupted as exc:  # what the vehicle holds, and that the files are whole
            raise OutputInterrupted(f"{out_dir} is complete; {exc}") from None
    if as_json:
        emit_json(planned.report if uploaded is None else {**planned.report, "upload": uploaded.to_dict()})
    else:
        click.echo(_plan_text(planned, out_dir))
        if uploaded is not None:
            click.echo(f"uploaded {uploaded.items} items to {upload_url} and verified them")


def _plan_with_progress(
    area: Area,
    config: MissionConfig,
    out_dir: Path,
    *,
    optimize: bool,
    scheduler: str | None,
    workers: int | None,
) -> Survey | Campaign:
    """:func:`auvmission.campaign.plan_area` with a progress bar and the campaign's news on stderr;
    a campaign is refused at once when ``out_dir`` holds a single plan's files."""
    from auvmission import destination
    from auvmission.campaign import plan_area
    from auvmission.campaign_report import CAMPAIGN_TOP_FILES, SORTIE_FILES

    def announce(text: str) -> None:
        click.echo(f"Campaign: {text}", err=True)
        note_output()
        # before its blocks are planned
        destination.check_campaign_destination(out_dir, SORTIE_FILES, CAMPAIGN_TOP_FILES)

    def block_done(done: int, total: int) -> None:
        click.echo(f"Campaign: {done} of {total} blocks planned", err=True)
        note_output()

    # the time search stops at its first plan that meets the requirement; the paper's annealing
    # goes on improving, and stops when it no longer does (or at its budget)
    by_time = config.optimizer.objective == "time"
    stops = "once it meets the requirement" if by_time else "once it no longer improves"
    with (
        progress_bar("Optimizing spacings", budget=True, stops=stops) as bar,
        heartbeat("Planning") as stage,
    ):
        return plan_area(
            area,
            config,
            optimize=optimize,
            scheduler=scheduler,
            workers=workers,
            progress=bar,
            block_progress=block_done,
            announce=announce,
            stage=stage,
        )


def _launch_note(config: MissionConfig) -> None:
    """Say that the transits from and to ``[campaign] launch`` are budgeted, not in the files."""
    if config.campaign.launch is not None:
        click.echo(
            "Note: the transits from and to [campaign] launch are counted in the time and energy, "
            "not written in the mission files: each mission starts at its first waypoint, where "
            "the vehicle dives (bring it there on the surface)",
            err=True,
        )
        note_output()


def _along_track_note(exposure: AlongTrackExposure | None) -> None:
    """Say how far the sonar runs' ends move along the track where nothing covers it."""
    said = exposure.note() if exposure is not None else None
    if said is not None:
        click.echo(f"Note: {said}", err=True)
        note_output()


def _refuse_broken_rules(findings: tuple[Finding, ...], profile: str) -> None:
    """Refuse a planned mission that breaks a rule of the vehicle (nothing is written)."""
    errors = [f for f in findings if f.severity == "error"]
    if errors:
        first = errors[0]
        where = f"item {first.seq}: " if first.seq is not None else ""
        more = f" (and {len(errors) - 1} more: auvmission check)" if len(errors) > 1 else ""
        raise DomainError(
            f"the planned mission breaks a rule of the {profile} vehicle: {where}{first.message}{more}; "
            "nothing written"
        )


def _given(name: str) -> bool:
    """Whether the command line gave option ``name`` (not its default)."""
    from click.core import ParameterSource

    return click.get_current_context().get_parameter_source(name) == ParameterSource.COMMANDLINE


def _refuse_link_options_without_upload() -> None:
    """Refuse --baud, --wait and --target-system without --upload: they set a link that is never
    opened."""
    for name, option in (("baud", "--baud"), ("wait_s", "--wait"), ("target_system", "--target-system")):
        if _given(name):
            raise DomainError(f"{option} sets the --upload's link; without --upload nothing is sent")


def _unused_campaign_options(scheduler: str | None, workers: int | None) -> None:
    """Say that --scheduler or --workers went unused: the area fits one sortie, planned here."""
    unused = [o for o, v in (("--scheduler", scheduler), ("--workers", workers)) if v is not None]
    if unused:
        click.echo(
            f"Note: {' and '.join(unused)} not used: the area fits one sortie, planned in this "
            "process (they plan a campaign's blocks)",
            err=True,
        )
        note_output()


def _check_scheduler(address: str) -> None:
    """Refuse a scheduler address that is not ``tcp://HOST:PORT`` (or another Dask protocol)."""
    import re

    found = re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(?::(\d{1,5}))?/?", address)
    if not found:
        raise click.BadParameter(
            f"{address!r} is not a Dask scheduler address: give tcp://HOST:PORT", param_hint="--scheduler"
        )
    if found.group(2) is not None and not 1 <= int(found.group(2)) <= 65535:  # found by an audit
        raise click.BadParameter(
            f"{address!r} names port {int(found.group(2))}: a port is 1 to 65535", param_hint="--scheduler"
        )


def _finish_campaign(
    campaign: Campaign, out_dir: Path, *, strict: bool, upload_url: str | None, as_json: bool
) -> None:
    """Check, write and report a planned campaign (the campaign branch of ``plan``)."""
    from auvmission import destination, outputs
    from auvmission.campaign_report import campaign_files, campaign_summary
    from auvmission.certainty import table_text

    for sortie in campaign.sorties:
        errors = [f for f in sortie.survey.findings if f.severity == "error"]
        if errors:
            first = errors[0]
            where = f"item {first.seq}: " if first.seq is not None else ""
            raise DomainError(
                f"{sortie.name}'s mission breaks a rule of the {campaign.config.vehicle.profile} vehicle: "
                f"{where}{first.message}; nothing written"
            )
    if strict and not campaign.met:
        raise DomainError(
            f"the campaign falls short of its requirement: {campaign.shortfall}; nothing written"
        )
    if strict and campaign.caveat:  # --strict writes only a campaign that keeps its margin too
        raise DomainError(f"{campaign.caveat}; --strict: nothing written")
    files = campaign_files(campaign)
    stale = destination.check_plan_kind(out_dir, files)
    outputs.write_files(out_dir, files, done=lambda: output_pending(out_dir, written=True), remove=stale)
    if stale:
        more = f" and {len(stale) - 3} more" if len(stale) > 3 else ""
        click.echo(
            f"Note: {out_dir} held an earlier campaign of more sorties: its {', '.join(stale[:3])}{more} "
            "went with it",
            err=True,
        )
        note_output()
    _launch_note(campaign.config)
    _along_track_note(campaign.along_track)
    if not campaign.met:
        click.echo(f"Warning: the campaign falls short: {campaign.shortfall}", err=True)
    verdict = "meets it" if campaign.met else "falls short, as said above"
    for sortie in campaign.sorties:  # a sortie's own warning, for its block alone
        if sortie.survey.caveat:
            click.echo(
                f"Note: {sortie.name}'s report.json, for its block alone: {sortie.survey.caveat}; the "
                f"campaign's requirement is the whole area's map, every sortie together, which {verdict}",
                err=True,
            )
    if not as_json:
        click.echo("Whole area, every sortie together:")
        click.echo(table_text(campaign.certainty))
        click.echo(_campaign_text(campaign))
        click.echo(f"written to {out_dir}/")
    if upload_url is None:
        if as_json:
            emit_json(campaign_summary(campaign))
    else:  # a failure: no JSON on stdout
        raise DomainError(
            f"not uploading: the plan is a campaign of {len(campaign.sorties)} sorties; upload each "
            f"sortie's mission.waypoints with `auvmission upload` (files are written in {out_dir}/)"
        )


def _campaign_text(campaign: Campaign) -> str:
    """The campaign's schedule, as text: each vehicle's sorties, when they start and what they cost."""
    schedule = campaign.schedule
    lines = [
        f"{len(campaign.sorties)} sorties, campaign {schedule.makespan_s / 3600:.2f} h "
        f"({'optimal' if schedule.exact else 'heuristic'} schedule, "
        f"bound {schedule.lower_bound_s / 3600:.2f} h)",
        "Vehicle  sortie      start h  time h  energy Wh  fixes  items",
    ]
    rows = zip(schedule.sorties, schedule.start_s, schedule.end_s, strict=True)
    for vehicle, (group, starts, end) in enumerate(rows, start=1):
        for k, start_s in zip(group, starts, strict=True):
            s = campaign.sorties[k]
            lines.append(
                f"{vehicle:7d}  {s.name:<10} {start_s / 3600:7.2f}  {s.duration_s / 3600:6.2f}  "
                f"{s.energy_wh:9.0f}  {s.fixes:5d}  {s.items:5d}"
            )
        lines.append(f"{vehicle:7d}  ends at {end / 3600:.2f} h")
    for hold in campaign.holds:
        lines.append(
            f"{campaign.sorties[hold.sortie].name} held back {hold.held_s / 60:.0f} min to pass clear of "
            f"{campaign.sorties[hold.clear_of].name}, flown by another vehicle at the same time"
        )
    return "\n".join(lines)


def _baseline_text(survey: Survey) -> str:
    """The planned mission beside the baselines: mean P, MinRatio, fixes, time and energy."""
    rows = [("this plan", survey.certainty.mean, survey.certainty.min_ratio, survey.summary)]
    rows += [(b.name, b.mean, b.min_ratio, b.summary) for b in survey.baselines]
    lines = ["Plan                 mean P %  MinRatio %  fixes  time h  energy Wh"]
    for name, mean, ratio, s in rows:
        lines.append(
            f"{name:<20} {100 * mean:8.3f}  {100 * ratio:10.3f}  {s.fixes:5d}  "
            f"{s.duration_s / 3600:6.2f}  {s.energy_wh:9.0f}"
        )
    return "\n".join(lines)


def _plan_text(survey: Survey, out_dir: Path) -> str:
    """The planned mission in one line (against the budgets), and where it was written."""
    s, feas = survey.summary, survey.summary.feasibility
    return (
        f"{len(survey.plan.pattern.transects)} transects, {s.fixes} surfacings, "
        f"{s.items} mission items, {s.length_m / 1000:.2f} km, "
        f"{s.duration_s / 3600:.2f} h, {s.energy_wh:.0f} Wh "
        f"({'within' if feas.feasible else 'OVER'} budget: {feas.usable_endurance_s / 3600:.2f} h, "
        f"{feas.usable_battery_wh:.0f} Wh after the {feas.reserve_fraction:.0%} reserve)"
        f"\nwritten to {out_dir}/"
    )


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=MISSION_OR_CAMPAIGN)
@config_option
@json_option
@handle_errors
def info(mission_path: Path, config_path: Path | None, as_json: bool) -> None:
    """Summarise any mission file (.waypoints, .txt, .plan or auvmission .geojson), or a
    campaign folder (every sortie and the whole campaign)."""
    from auvmission.formats import read_mission
    from auvmission.mission_info import describe_campaign, describe_mission

    folder = campaign_folder_of(mission_path, config_path)
    if folder is not None:
        from auvmission.campaign_folder import sortie_budget_problems, warn_schedule_mismatches

        # each sortie's own figures leave its transits out; whether it fits is said with them
        # (found by an audit: every sortie said feasible where replay DIR found 8 past the budget)
        campaign = dataclasses.replace(
            describe_campaign(folder), budget_problems=tuple(sortie_budget_problems(folder))
        )
        warn_schedule_mismatches(
            folder, {s.name: (s.info.items, s.info.duration_s) for s in campaign.sorties}
        )
        if as_json:
            emit_json(campaign.to_dict())
        else:
            click.echo(_campaign_info_text(campaign))
            for s in campaign.sorties:  # found by an audit: said for the file alone, not the folder
                for seq, why in s.info.notes:
                    click.echo(f"  {s.name} item {seq}: {why}", err=True)
        return
    config = load_config(config_path)
    mission = read_mission(mission_path)
    described = describe_mission(mission, config)
    if as_json:
        emit_json({"file": str(mission_path), **described.to_dict()})
        return
    click.echo(_info_text(mission_path, described))
    if config_path is None:  # found by an audit: the energy was the default vehicle's, unsaid
        click.echo("  (the default vehicle's speeds, powers and surface wait: give --config for yours)")
    for seq, why in described.notes:
        click.echo(f"  item {seq}: {why}", err=True)


def _info_text(path: Path, info: MissionInfo) -> str:
    """``info`` of a mission file, as text."""
    from auvmission.items import counted

    lines = [
        f"{path}: {counted(info.items, 'item')} (home included)",
        f"  home {info.home_lat_deg:.8f}, {info.home_lon_deg:.8f}" + ("" if info.home_set else " (not set)"),
    ]
    lines += [f"  {count:5d} x {name}" for name, count in info.commands]
    if info.fence_items or info.rally_points:
        lines.append(
            f"  fence: {counted(info.fence_items, 'item')}, rally: {counted(info.rally_points, 'point')}"
        )
    if info.depth_max_m is not None:
        lines.append(f"  depth {info.depth_min_m:.2f} m to {info.depth_max_m:.2f} m")
    lines.append(
        f"  {info.length_m / 1000:.3f} km, {info.duration_s / 60:.1f} min, "
        f"{info.energy_wh:.1f} Wh, {_fixes(info.fixes)}"
    )
    if info.summary is not None and info.summary.fixes:
        lines.append(f"  longest time between fixes {info.summary.max_time_between_fixes_s / 60:.1f} min")
    lines.append("  " + _budget_text(info.feasibility))
    return "\n".join(lines)


def _budget(value: float) -> str:
    """A budget in whole units, or to three figures below 100 (a 0.4 Wh budget is not "0 Wh")."""
    return f"{value:.0f}" if value >= 100 else f"{value:.3g}"


def _budget_text(f: Feasibility) -> str:
    """The budget verdict of ``info`` (found by an audit: only ``--json`` carried it): within, or
    what is over, with the usable budgets (less the reserve)."""
    over = [
        what
        for what, ok in (("time", f.time_ok), ("energy", f.energy_ok), ("items", f.items_ok))
        if ok is False
    ]
    reserve = f"after the {f.reserve_fraction:.0%} reserve"
    limits = f"usable {_budget(f.usable_endurance_s)} s and {_budget(f.usable_battery_wh)} Wh {reserve}"
    if f.max_mission_items:
        limits += f"; at most {f.max_mission_items} items"
    verdict = "OVER budget: " + ", ".join(over) if over else "within budget"
    return f"{verdict} ({limits})"


def _fixes(count: int) -> str:
    """``1 GPS fix``, ``5 GPS fixes`` (found by an audit: "1 GPS fixes")."""
    return f"{count} GPS fix{'' if count == 1 else 'es'}"


def _campaign_info_text(campaign: CampaignInfo) -> str:
    """``info`` of a campaign folder, as text: each sortie's file and the totals."""
    lines = [f"{campaign.path}: campaign of {len(campaign.sorties)} sorties"]
    for s in campaign.sorties:
        lines.append(
            f"  {s.name}: {s.info.items} items, {s.info.length_m / 1000:.3f} km, "
            f"{s.info.duration_s / 60:.1f} min, {s.info.energy_wh:.1f} Wh, {_fixes(s.info.fixes)}"
        )
    lines.append(
        f"  total: {campaign.length_m / 1000:.3f} km, {campaign.duration_s / 3600:.2f} h of missions, "
        f"{campaign.energy_wh:.0f} Wh, {_fixes(campaign.fixes)}"
    )
    if isinstance(campaign.campaign_s, int | float):
        vehicles = len(campaign.vehicles or [])
        plural = "" if vehicles == 1 else "s"
        lines.append(f"  campaign length {campaign.campaign_s / 3600:.2f} h with {vehicles} vehicle{plural}")
    lines.append("  (each sortie's time and energy without its transits)")
    lines += [f"  does not fit: {p}" for p in campaign.budget_problems]
    return "\n".join(lines)


@click.command(cls=NetCommand)
@click.argument("in_path", metavar="IN", type=GivenPath(dir_okay=False, path_type=Path))
@click.argument("out_path", metavar="OUT", type=GivenPath(names_file=True, path_type=Path))
@click.option(
    "--speed",
    "speed_mps",
    type=float,
    default=None,
    help="Cruise speed written in a .plan, m/s in [0.05, 20] (default: the mission's DO_CHANGE_SPEED); "
    "only for a .plan.",
)
@click.option(
    "--drop-fence", is_flag=True, help="Leave the geofence out (for a format with no place for it)."
)
@click.option(
    "--drop-rally", is_flag=True, help="Leave the rally points out (for a format with no place for them)."
)
@handle_errors
def convert(
    in_path: Path, out_path: Path, speed_mps: float | None, drop_fence: bool, drop_rally: bool
) -> None:
    """Convert a mission between .waypoints/.txt, .plan and .geojson. A format that cannot keep
    what the mission means (a fence beside a mission in a .waypoints) is refused, unless the
    fence or rally points are dropped on purpose; the file written is read back and compared."""
    from auvmission import formats, outputs
    from auvmission.config import VehicleConfig
    from auvmission.config_ranges import RANGES
    from auvmission.delivery import cruise_speed_mps
    from auvmission.errors import AuvMissionWarning
    from auvmission.format_plan import (
        plan_editing_losses,
        plan_settings,
        plan_settings_changes,
        plan_settings_lost,
        unread_plan_settings,
        written_plan_settings,
    )
    from auvmission.formats import read_mission
    from auvmission.inputs import read_text
    from auvmission.items import counted

    if speed_mps is not None and not RANGES["vehicle"]["speed_mps"].contains(speed_mps):
        raise DomainError(
            f"--speed {speed_mps} is out of range: it must lie in {RANGES['vehicle']['speed_mps'].text()}"
        )
    mission = read_mission(in_path)
    if out_path.suffix.lower() not in formats.MISSION_SUFFIXES:
        raise DomainError(f"{out_path} has an unknown type: use one of {', '.join(formats.MISSION_SUFFIXES)}")
    if out_path.exists() and os.path.samefile(in_path, out_path):
        # found by an audit: a .plan converted onto itself lost its survey polygons, the only
        # copy of them, with a warning and exit 0
        raise DomainError(
            f"{out_path} is the file being converted: write the conversion to another file "
            "(a conversion may leave out what only the source holds)"
        )
    if speed_mps is not None and out_path.suffix.lower() != ".plan":  # found by an audit: ignored
        raise DomainError(
            f"--speed sets a .plan's cruise speed; {out_path.suffix} files have no place for it "
            "(the vehicle's speed there is the mission's DO_CHANGE_SPEED)"
        )
    dropped = []
    if drop_fence and mission.fence:
        dropped.append(counted(len(mission.fence), "fence item"))
        mission = dataclasses.replace(mission, fence=())
    if drop_rally and mission.rally:
        dropped.append(counted(len(mission.rally), "rally point"))
        mission = dataclasses.replace(mission, rally=())
    source = read_text(in_path, what="mission file") if in_path.suffix.lower() == ".plan" else ""
    planned = plan_settings(source).get("cruiseSpeed", VehicleConfig().speed_mps)  # a .plan's own
    asked = speed_mps is not None
    flown = cruise_speed_mps(mission, math.nan)  # the mission's own DO_CHANGE_SPEED, if any
    if asked and math.isfinite(flown) and flown != speed_mps:  # found by an audit: said nothing
        warnings.warn(
            f"--speed {speed_mps:g} sets the .plan's cruiseSpeed (what QGroundControl shows and estimates "
            f"with); the vehicle flies at the mission's own DO_CHANGE_SPEED, {flown:g} m/s",
            AuvMissionWarning,
            stacklevel=1,
        )
    if speed_mps is None:
        in_range = RANGES["vehicle"]["speed_mps"].contains(planned)
        speed_mps = cruise_speed_mps(mission, planned if in_range else VehicleConfig().speed_mps)
    output_pending(out_path)
    text = formats.mission_text(mission, out_path.suffix.lower(), cruise_speed_mps=speed_mps)
    for key, value in unread_plan_settings(source).items() if source else ():
        to_plan = out_path.suffix.lower() == ".plan"
        written_as = f"{written_plan_settings(speed_mps)[key]!r} is written" if to_plan else "it is not kept"
        warnings.warn(
            f"{in_path}: the mission's {key} {value!r} is not a number: {written_as}",
            AuvMissionWarning,
            stacklevel=1,
        )
    for loss in plan_editing_losses(source) if source else []:
        warnings.warn(f"{in_path}: {loss}", AuvMissionWarning, stacklevel=1)
    if source and out_path.suffix.lower() == ".plan":
        for change in plan_settings_changes(source, text):
            speed = change.startswith(("cruiseSpeed", "hoverSpeed"))
            why = "as --speed asks" if asked and speed else "auvmission writes ArduSub plans"
            warnings.warn(f"{in_path}: the mission's {change} ({why})", AuvMissionWarning, stacklevel=1)
    elif source:  # found by an audit: a .plan's speeds went without a word through a .geojson
        # what a .plan converted from the file written says: its DO_CHANGE_SPEED, or the default
        # (found by an audit: this compared against the source's own cruiseSpeed, so said nothing)
        again = written_plan_settings(cruise_speed_mps(mission, VehicleConfig().speed_mps))
        for key, value in plan_settings_lost(source, again).items():
            warnings.warn(
                f"{in_path}: the mission's {key} {value!r} is not kept: a {out_path.suffix} file has no "
                f"place for it (a .plan written from it says {again[key]!r})",
                AuvMissionWarning,
                stacklevel=1,
            )
    outputs.write_file(out_path, text, done=lambda: output_pending(out_path, written=True))
    with warnings.catch_warnings():  # said above: the summary says what the file holds
        warnings.simplefilter("ignore", AuvMissionWarning)
        written = formats.parse_mission_text(text, out_path.suffix, source=str(out_path))
    kept = ", ".join(
        counted(n, noun)
        for n, noun in (
            (len(written.items), "mission item"),  # after home, which is said apart
            (len(written.fence), "fence item"),
            (len(written.rally), "rally point"),
        )
    )
    note = f"; dropped {', '.join(dropped)} as asked" if dropped else ""
    # found by audits: info counts home, this did not; a home the format drops was still said
    home = "home and " if written.home_set else ""
    click.echo(f"{in_path} -> {out_path} ({home}{kept}{note})", err=True)


#: The commands of this module, registered on the group by :mod:`cli.main`.
COMMANDS = (plan, info, convert)
