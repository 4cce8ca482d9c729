"""The planning verbs: plan, info, convert, evaluate, replay and check (thin layers over the library)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import click

# Only light modules at the top: ``auvmission --help``, ``info`` and ``check`` must not wait for
# scipy, matplotlib or pymavlink; each command imports the library modules it uses.
from auvmission.config_file import load_config
from auvmission.enums import ObservationMode, Profile, SonarLegs
from auvmission.limits import MAX_MONTE_CARLO_SAMPLES, MAX_REPLAY_RUNS

if TYPE_CHECKING:
    from auvmission.config import MissionConfig
    from auvmission.findings import Finding
    from auvmission.items import Mission
from cli.net import NetCommand
from cli.options import (
    BAUD,
    MISSION_OR_CAMPAIGN,
    DomainError,
    area_option,
    check_link_arguments,
    config_option,
    emit_json,
    handle_errors,
    json_option,
    output_pending,
    progress_bar,
    wait_option,
)


def _campaign_folder(path: Path, config_path: Path | None):
    """The campaign folder at ``path``, or None when ``path`` is a mission file."""
    if not path.is_dir():
        return None
    from auvmission.campaign_folder import is_campaign_dir, read_campaign

    if not is_campaign_dir(path):
        raise click.BadParameter(
            f"{path} is a folder without a campaign.json: give a mission file or a campaign folder",
            param_hint="MISSION",
        )
    return read_campaign(path, config=load_config(config_path) if config_path is not None else None)


def _need_area(area_path: Path | None) -> Path:
    if area_path is None:
        raise click.UsageError("Missing option '--area' (a mission file needs the area it should cover).")
    return area_path


#: The files ``evaluate -o`` and ``replay -o`` write.
EVALUATE_FILES = ("certainty.png", "certainty.asc", "certainty.prj")
REPLAY_FILES = ("replay.png", "replay-run0.png", "calibration.png", "replay.json")


@click.command(cls=NetCommand)
@click.argument("area_path", metavar="AREA", type=click.Path(dir_okay=False, path_type=Path))
@config_option
@click.option(
    "-o",
    "--output",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Output folder (default ./<area stem>-mission/); written all together or left as it was.",
)
@click.option(
    "--no-optimize",
    is_flag=True,
    help="Skip the spacing optimizer: uniform spacing with greedy, redistributed surfacings.",
)
@click.option(
    "--strict",
    is_flag=True,
    help="Exit 1 and write nothing when the plan falls short of the requirement or the budget.",
)
@click.option(
    "--upload",
    "upload_url",
    default=None,
    help="After writing, upload and verify the mission over this connection (see `upload --help`).",
)
@click.option("--baud", type=BAUD, default=57600, show_default=True, help="Serial baud rate for --upload.")
@click.option("--signing-key", default=None, help="MAVLink 2 signing key for --upload.")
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
    wait_s: float,
    workers: int | None,
    scheduler: str | None,
    as_json: bool,
) -> None:
    """Plan a survey of AREA and write mission.waypoints, mission.plan, mission.geojson and
    report.json (paper section 4.2: surfacings, then simulated annealing over the spacings).

    An area one sortie cannot hold (endurance or battery less the reserve, mission items) is
    planned as a campaign: campaign.json, campaign.geojson, certainty.png and a folder of
    mission files per sortie."""
    from auvmission import destination
    from auvmission.area import read_area
    from auvmission.campaign import Campaign, plan_area
    from auvmission.certainty import table_text
    from auvmission.survey import SURVEY_FILES, write_survey

    config = load_config(config_path)
    area = read_area(area_path)
    out_dir = out_dir or Path(f"{area_path.stem}-mission")
    destination.check_folder(out_dir, SURVEY_FILES)  # before the work, not after it
    output_pending(out_dir)
    if upload_url is not None:
        check_link_arguments(upload_url, baud, wait_s)
    if scheduler is not None:
        _check_scheduler(scheduler)

    def announce(text: str) -> None:
        click.echo(f"Campaign: {text}", err=True)

    def block_done(done: int, total: int) -> None:
        click.echo(f"Campaign: {done} of {total} blocks planned", err=True)

    with progress_bar("Optimizing spacings") as bar:
        planned = plan_area(
            area,
            config,
            optimize=not no_optimize,
            scheduler=scheduler,
            workers=workers,
            progress=bar,
            block_progress=block_done,
            announce=announce,
        )
    if isinstance(planned, Campaign):
        _finish_campaign(planned, out_dir, strict=strict, upload_url=upload_url, as_json=as_json)
        return
    survey = planned
    summary = survey.report
    errors = [f for f in survey.findings if f.severity == "error"]
    if errors:
        first = errors[0]
        where = f"item {first.seq}: " if first.seq is not None else ""
        more = f" (and {len(errors) - 1} more: auvmission check)" if len(errors) > 1 else ""
        raise DomainError(
            f"the planned mission breaks a rule of the {config.vehicle.profile} vehicle: "
            f"{where}{first.message}{more}; nothing written"
        )
    if strict and not survey.met:
        raise DomainError(f"the plan falls short of its requirement: {survey.shortfall}; nothing written")
    write_survey(survey, out_dir, done=lambda: output_pending(out_dir, written=True))
    if not survey.met:
        click.echo(f"Warning: the best plan found falls short: {survey.shortfall}", err=True)
    if not as_json:
        if survey.initial is not None:
            click.echo("Before optimization (table 1):")
            click.echo(table_text(survey.initial))
        click.echo("Planned mission (table 2):")
        click.echo(table_text(survey.certainty))
        click.echo(_baseline_text(summary))
    if upload_url is not None:
        if not survey.met:
            raise DomainError(
                "not uploading: the plan falls short of its requirement (files are written for review)"
            )
        from cli.vehicle import upload_mission

        summary = {
            **summary,
            "upload": upload_mission(
                survey.mission,
                url=upload_url,
                baud=baud,
                signing_key=signing_key,
                wait_s=wait_s,
                target_system=None,
                target_component=None,
                verify=True,
            ),
        }
    if as_json:
        emit_json(summary)
    else:
        _print_summary(summary, out_dir)
        if "upload" in summary:
            up = summary["upload"]
            click.echo(f"uploaded {up['items']} items to {upload_url} and verified them")


def _check_scheduler(address: str) -> None:
    """Refuse a scheduler address that is not ``tcp://HOST:PORT`` (or another Dask protocol)."""
    import re

    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?/?", address):
        raise click.BadParameter(
            f"{address!r} is not a Dask scheduler address: give tcp://HOST:PORT", param_hint="--scheduler"
        )


def _finish_campaign(campaign, out_dir: Path, *, strict: bool, upload_url: str | None, as_json: bool) -> None:
    """Check, write and report a planned campaign (the campaign branch of ``plan``)."""
    from auvmission import outputs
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
    files = campaign_files(campaign)
    outputs.write_files(out_dir, files, done=lambda: output_pending(out_dir, written=True))
    if not campaign.met:
        click.echo(f"Warning: the campaign falls short: {campaign.shortfall}", err=True)
    summary = campaign_summary(campaign)
    if not as_json:
        click.echo("Whole area, every sortie together:")
        click.echo(table_text(campaign.certainty))
        click.echo(_campaign_text(summary))
        click.echo(f"written to {out_dir}/")
    if upload_url is None:
        if as_json:
            emit_json(summary)
    else:  # a failure: no JSON on stdout
        raise DomainError(
            f"not uploading: the plan is a campaign of {len(campaign.sorties)} sorties; upload each "
            f"sortie's mission.waypoints with `auvmission upload` (files are written in {out_dir}/)"
        )


def _campaign_text(summary: dict) -> str:
    lines = [
        f"{summary['sorties']} sorties, campaign {summary['campaign_s'] / 3600:.2f} h "
        f"({'optimal' if summary['schedule']['exact'] else 'heuristic'} schedule, "
        f"bound {summary['schedule']['lower_bound_s'] / 3600:.2f} h)",
        "Vehicle  sortie      start h  time h  energy Wh  fixes  items",
    ]
    for v in summary["vehicles"]:
        for row in v["sorties"]:
            lines.append(
                f"{v['vehicle']:7d}  {row['sortie']:<10} {row['start_s'] / 3600:7.2f}  "
                f"{row['duration_s'] / 3600:6.2f}  {row['energy_wh']:9.0f}  {row['fixes']:5d}  "
                f"{row['items']:5d}"
            )
        lines.append(f"{v['vehicle']:7d}  ends at {v['end_s'] / 3600:.2f} h")
    return "\n".join(lines)


def _baseline_text(summary: dict) -> str:
    rows = [("this plan", summary["certainty"]["mean"], summary["certainty"]["min_ratio"], summary)]
    rows += [(b["name"], b["mean"], b["min_ratio"], b) for b in summary["baselines"]]
    lines = ["Plan                 mean P %  MinRatio %  fixes  time h  energy Wh"]
    for name, mean, ratio, s in rows:
        lines.append(
            f"{name:<20} {100 * mean:8.3f}  {100 * ratio:10.3f}  {s['fixes']:5d}  "
            f"{s['duration_s'] / 3600:6.2f}  {s['energy_wh']:9.0f}"
        )
    return "\n".join(lines)


def _print_summary(summary: dict, out_dir: Path) -> None:
    feas = summary["feasibility"]
    click.echo(
        f"{summary['transects']} transects, {len(summary['surfacings'])} surfacings, "
        f"{summary['items']} mission items, {summary['length_m'] / 1000:.2f} km, "
        f"{summary['duration_s'] / 3600:.2f} h, {summary['energy_wh']:.0f} Wh "
        f"({'within' if feas['feasible'] else 'OVER'} budget: {feas['usable_endurance_s'] / 3600:.2f} h, "
        f"{feas['usable_battery_wh']:.0f} Wh after the {feas['reserve_fraction']:.0%} reserve)"
    )
    click.echo(f"written to {out_dir}/")


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=MISSION_OR_CAMPAIGN)
@config_option
@json_option
@handle_errors
def info(mission_path: Path, config_path: Path | None, as_json: bool) -> None:
    """Summarise any mission file (.waypoints, .txt, .plan or auvmission .geojson), or a
    campaign folder (every sortie and the whole campaign)."""
    from auvmission.formats import read_mission

    folder = _campaign_folder(mission_path, config_path)
    if folder is not None:
        _campaign_info(folder, as_json)
        return
    config = load_config(config_path)
    mission = read_mission(mission_path)
    summary = {"file": str(mission_path), **mission_info(mission, config)}
    if as_json:
        emit_json(summary)
        return
    home = mission.home
    click.echo(f"{mission_path}: {summary['items']} items (home included)")
    click.echo(f"  home {home.lat_deg:.8f}, {home.lon_deg:.8f}" + ("" if mission.home_set else " (not set)"))
    for name, count in summary["commands"].items():
        click.echo(f"  {count:5d} x {name}")
    if mission.fence or mission.rally:
        click.echo(f"  fence: {len(mission.fence)} items, rally: {len(mission.rally)} points")
    depth = summary["depth_m"]
    if depth["max"] is not None:
        click.echo(f"  depth {depth['min']:.2f} m to {depth['max']:.2f} m")
    click.echo(
        f"  {summary['length_m'] / 1000:.3f} km, {summary['duration_s'] / 60:.1f} min, "
        f"{summary['energy_wh']:.1f} Wh, {summary['fixes']} GPS fixes"
    )
    for row in summary["unsupported_items"]:
        click.echo(f"  item {row['seq']}: {row['why']}", err=True)


def _campaign_info(folder, as_json: bool) -> None:
    """``info`` of a campaign folder: each sortie's file as ``info`` reads it, and the totals."""
    from auvmission.formats import read_mission

    sorties = []
    for path in folder.sortie_paths:
        summary = mission_info(read_mission(path), folder.config)
        sorties.append({"sortie": path.parent.name, "file": str(path), **summary})
    plan = folder.summary
    out = {
        "campaign": str(folder.path),
        "sorties": len(sorties),
        "campaign_s": plan.get("campaign_s"),
        "vehicles": plan.get("vehicles"),
        "items": sum(s["items"] for s in sorties),
        "length_m": round(sum(s["length_m"] for s in sorties), 3),
        "duration_s": round(sum(s["duration_s"] for s in sorties), 3),
        "energy_wh": round(sum(s["energy_wh"] for s in sorties), 3),
        "fixes": sum(s["fixes"] for s in sorties),
        "missions": sorties,
    }
    if as_json:
        emit_json(out)
        return
    click.echo(f"{folder.path}: campaign of {len(sorties)} sorties")
    for s in sorties:
        click.echo(
            f"  {s['sortie']}: {s['items']} items, {s['length_m'] / 1000:.3f} km, "
            f"{s['duration_s'] / 60:.1f} min, {s['energy_wh']:.1f} Wh, {s['fixes']} GPS fixes"
        )
    click.echo(
        f"  total: {out['length_m'] / 1000:.3f} km, {out['duration_s'] / 3600:.2f} h of missions, "
        f"{out['energy_wh']:.0f} Wh, {out['fixes']} GPS fixes"
    )
    if isinstance(out["campaign_s"], int | float):
        vehicles = len(plan.get("vehicles") or [])
        plural = "" if vehicles == 1 else "s"
        click.echo(f"  campaign length {out['campaign_s'] / 3600:.2f} h with {vehicles} vehicle{plural}")


def mission_info(mission: Mission, config: MissionConfig) -> dict:
    """The summary of ``info``: items, commands, depths, length, time, energy, fence, rally."""
    import numpy as np

    from auvmission import report
    from auvmission.items import command_name
    from auvmission.timeline import fly_mission, item_depths_m

    home = mission.home
    flown = fly_mission(mission, config)
    projection, seabed, timeline = flown.projection, flown.seabed, flown.timeline
    commands: dict[str, int] = {}
    for item in mission.items:
        name = command_name(item.command)
        commands[name] = commands.get(name, 0) + 1
    base = {
        "home": {"lat": home.lat_deg, "lon": home.lon_deg, "alt_m": home.alt_m, "set": mission.home_set},
        "commands": commands,
        "fence_items": len(mission.fence),
        "rally_points": len(mission.rally),
    }
    located = [seq for seq, it in enumerate(mission.all_items) if seq > 0 and it.has_position]
    if not located or timeline is None:  # an empty (header-only, home-only, fence or rally) mission
        return {
            **base,
            "items": len(mission) if mission.home_set or mission.items else 0,
            "depth_m": {"min": None, "max": None},
            "length_m": 0.0,
            "duration_s": 0.0,
            "energy_wh": 0.0,
            "fixes": 0,
            "max_time_between_fixes_s": 0.0,
            "unsupported_items": [],
        }
    items = mission.all_items
    xs, ys = projection.to_xy([items[k].lon_deg for k in located], [items[k].lat_deg for k in located])
    xy = np.zeros((len(items), 2))
    xy[located] = np.column_stack([xs, ys])
    depths = item_depths_m(mission, xy, seabed=seabed)[located]
    below = depths[depths > 0]
    depth = (
        {"min": float(below.min()), "max": float(below.max())} if len(below) else {"min": None, "max": None}
    )
    return {**base, "depth_m": depth, **report.mission_summary(mission, timeline, config)}


@click.command(cls=NetCommand)
@click.argument("in_path", metavar="IN", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("out_path", metavar="OUT", type=click.Path(path_type=Path))
@click.option(
    "--speed",
    "speed_mps",
    type=float,
    default=None,
    help="Cruise speed written in a .plan (default: the mission's DO_CHANGE_SPEED).",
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
    from auvmission.formats import read_mission

    if speed_mps is not None and not RANGES["vehicle"]["speed_mps"].contains(speed_mps):
        raise DomainError(
            f"--speed {speed_mps} is out of range: it must lie in {RANGES['vehicle']['speed_mps'].text()}"
        )
    mission = read_mission(in_path)
    if out_path.suffix.lower() not in formats.MISSION_SUFFIXES:
        raise DomainError(f"{out_path} has an unknown type: use one of {', '.join(formats.MISSION_SUFFIXES)}")
    dropped = []
    if drop_fence and mission.fence:
        dropped.append(f"{len(mission.fence)} fence items")
        mission = dataclasses.replace(mission, fence=())
    if drop_rally and mission.rally:
        dropped.append(f"{len(mission.rally)} rally points")
        mission = dataclasses.replace(mission, rally=())
    if speed_mps is None:
        speed_mps = cruise_speed_mps(mission, VehicleConfig().speed_mps)
    output_pending(out_path)
    text = formats.mission_text(mission, out_path.suffix.lower(), cruise_speed_mps=speed_mps)
    outputs.write_file(out_path, text, done=lambda: output_pending(out_path, written=True))
    kept = (
        f"{len(mission.items)} mission items, {len(mission.fence)} fence items, "
        f"{len(mission.rally)} rally points"
    )
    note = f"; dropped {', '.join(dropped)} as asked" if dropped else ""
    click.echo(f"{in_path} -> {out_path} ({kept}{note})", err=True)


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=MISSION_OR_CAMPAIGN)
@area_option
@config_option
@click.option(
    "--observations",
    type=click.Choice(ObservationMode.values()),
    default=None,
    help="How looks combine (default: the mission file's).",
)
@click.option(
    "--sonar-legs",
    "sonar_mode",
    type=click.Choice(SonarLegs.values()),
    default=None,
    help="Which legs carry sonar data: parallel to the transects, all submerged legs, or those "
    "the payload commands log (default: the mission file's).",
)
@click.option(
    "--samples",
    type=click.IntRange(1, MAX_MONTE_CARLO_SAMPLES),
    default=None,
    help=f"Samples of the monte-carlo model (at most {MAX_MONTE_CARLO_SAMPLES:,}).",
)
@click.option(
    "-o",
    "--output",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Write certainty.png and certainty.asc/.prj here (all together or none).",
)
@json_option
@handle_errors
def evaluate(
    mission_path: Path,
    area_path: Path,
    config_path: Path | None,
    observations: str | None,
    sonar_mode: str | None,
    samples: int | None,
    out_dir: Path | None,
    as_json: bool,
) -> None:
    """Certainty map P(Z >= Dmin) of any MISSION over AREA (paper section 4.1); of a campaign
    folder, the whole area's map under every sortie (each from its own GPS fix)."""
    from auvmission import destination, outputs
    from auvmission.area import read_area
    from auvmission.campaign_folder import evaluate_folder
    from auvmission.certainty import evaluate_mission, table_text
    from auvmission.formats import read_mission
    from auvmission.pictures import ascii_grid, certainty_png

    folder = _campaign_folder(mission_path, config_path)
    if folder is None:
        area_file = _need_area(area_path)
        config = load_config(config_path)
        mission = read_mission(mission_path)
        area = read_area(area_file)
    elif area_path is not None:
        folder = dataclasses.replace(folder, area=read_area(area_path))
    if out_dir is not None:
        destination.check_folder(out_dir, EVALUATE_FILES)
        output_pending(out_dir)
    with progress_bar("Monte Carlo") as bar:
        if folder is not None:
            cmap, projection, _ = evaluate_folder(
                folder, observations=observations, sonar_mode=sonar_mode, samples=samples, progress=bar
            )
        else:
            cmap, projection, _ = evaluate_mission(
                mission,
                area,
                config,
                observations=observations,
                sonar_mode=sonar_mode,
                samples=samples,
                progress=bar,
            )
    if out_dir is not None:
        asc, prj = ascii_grid(cmap, projection.crs)
        files: dict[str, str | bytes] = {
            "certainty.png": certainty_png(cmap),
            "certainty.asc": asc,
            "certainty.prj": prj,
        }
        outputs.write_files(out_dir, files, done=lambda: output_pending(out_dir, written=True))
    if as_json:
        emit_json(cmap.to_dict())
    else:
        click.echo(table_text(cmap))


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=MISSION_OR_CAMPAIGN)
@area_option
@config_option
@click.option(
    "--runs",
    type=click.IntRange(1, MAX_REPLAY_RUNS),
    default=1000,
    show_default=True,
    help=f"Replays to fly (at most {MAX_REPLAY_RUNS:,}).",
)
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the simulated drift."
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Processes to use (default: all cores; the result does not depend on it).",
)
@click.option(
    "--check",
    "do_check",
    is_flag=True,
    help="Exit 1 when the mission breaks its requirement (MinRatio, max_sigma_m, budget).",
)
@click.option(
    "-o",
    "--output",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Write replay.png, replay-run0.png, calibration.png and replay.json here (all or none).",
)
@json_option
@handle_errors
def replay(
    mission_path: Path,
    area_path: Path,
    config_path: Path | None,
    runs: int,
    seed: int,
    workers: int | None,
    do_check: bool,
    out_dir: Path | None,
    as_json: bool,
) -> None:
    """Fly MISSION over AREA many times with simulated drift and GPS fixes, and compare the
    result with the planner's correlated and independent predictions."""
    from auvmission import destination, outputs, report
    from auvmission import replay as rp
    from auvmission.area import read_area
    from auvmission.campaign_folder import folder_timeline, sortie_budget_problems
    from auvmission.formats import read_mission
    from auvmission.pictures import calibration_png, certainty_png

    folder = _campaign_folder(mission_path, config_path)
    if folder is None:
        area_file = _need_area(area_path)
        config = load_config(config_path)
        mission = read_mission(mission_path)
        area = read_area(area_file)
    else:
        config = folder.config
        area = read_area(area_path) if area_path is not None else folder.area
    rp.check_replay_arguments(runs=runs, seed=seed)
    if out_dir is not None:
        destination.check_folder(out_dir, REPLAY_FILES)
        output_pending(out_dir)
    with progress_bar(f"Replaying {runs} runs") as bar:
        if folder is not None:
            timeline, projection, _ = folder_timeline(dataclasses.replace(folder, area=area))
            result = rp.replay_timeline(
                timeline,
                projection.project(area),
                config,
                runs=runs,
                seed=seed,
                workers=workers,
                progress=bar,
            )
        else:
            result = rp.replay_mission(
                mission, area, config, runs=runs, seed=seed, workers=workers, progress=bar
            )
    tables = {name: rp.calibration(result, cmap) for name, cmap in rp.predictions(result, config).items()}
    if folder is None:
        broken = rp.check(result, config)
    else:  # the budgets are each sortie's, transits counted; the rest is the whole area's
        broken = rp.check(result, config, budgets=False) + sortie_budget_problems(folder)
    summary = {**result.to_dict(), "calibration": tables, "check": {"passed": not broken, "broken": broken}}
    if out_dir is not None:
        one = result.first_run.astype(float)
        files: dict[str, str | bytes] = {
            "replay.png": certainty_png(result.as_map(), title=f"replay of {runs} runs"),
            "replay-run0.png": certainty_png(result.as_map(one, "run 0"), title="run 0: detected cells"),
            "calibration.png": calibration_png(tables, runs=runs),
            "replay.json": report.dumps(summary),
        }
        outputs.write_files(out_dir, files, done=lambda: output_pending(out_dir, written=True))
    if as_json:
        emit_json(summary)
    else:
        click.echo(_replay_text(summary))
    for row in summary["unsupported_items"]:
        click.echo(f"Warning: item {row['seq']}: {row['why']}", err=True)
    if do_check and broken:
        raise DomainError("the mission breaks its requirement: " + "; ".join(broken))


def _replay_text(s: dict) -> str:
    frac = s["detected_fraction"]
    lines = [
        f"{s['runs']} replays, {s['cells']} cells of {s['cell_m'][0]:g} m x {s['cell_m'][1]:g} m",
        f"empirical mean P(Z >= Dmin) = {s['mean']:.3%}, MinRatio = {s['min_ratio']:.3%}",
        f"area detected per run: mean {frac['mean']:.3%}, 5th percentile {frac['p05']:.3%}, "
        f"worst {frac['min']:.3%}",
        f"holes per run {s['holes']['mean_per_run']:.2f}, largest {s['holes']['largest_m2']:.0f} m2; "
        f"max sigma {s['max_sigma_m']:.2f} m, longest between fixes {s['max_time_between_fixes_s']:.0f} s, "
        f"{s['duration_s'] / 3600:.2f} h, {s['energy_wh']:.0f} Wh",
        "Calibration   predicted mean  replay mean   |diff| per cell  MC noise",
    ]
    for name, t in s["calibration"].items():
        lines.append(
            f"{name:<12}  {t['predicted_mean']:14.4%}  {s['mean']:11.4%}  {t['mean_abs_difference']:15.2e}  "
            f"{t['monte_carlo_mad']:8.2e}"
        )
    lines.append("Reliability (correlated | independent): predicted bin -> cells, observed frequency")
    for name, t in s["calibration"].items():
        for r in t["reliability"]:
            lines.append(
                f"  {name:<11} [{r['predicted_from']:.4f}, {r['predicted_to']:.4f}): {r['cells']:7d} cells, "
                f"predicted {r['predicted_mean']:.5f}, observed {r['observed_mean']:.5f}"
            )
    lines.append(
        "check: " + ("passed" if s["check"]["passed"] else "FAILED: " + "; ".join(s["check"]["broken"]))
    )
    return "\n".join(lines)


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=click.Path(dir_okay=False, path_type=Path))
@config_option
@click.option(
    "--vehicle",
    type=click.Choice(Profile.values()),
    default=None,
    help="Whose rules: ardusub (ArduSub's AUTO mode) or generic (default: the mission file's profile).",
)
@json_option
@handle_errors
def check(mission_path: Path, config_path: Path | None, vehicle: str | None, as_json: bool) -> None:
    """Lint any MISSION against the vehicle: what it refuses, ignores or cannot fly. Exit 1 when
    there is an error (the vehicle will not fly the mission as written), 0 with warnings only."""
    from auvmission.check import check_mission
    from auvmission.formats import read_mission

    config = load_config(config_path)
    mission = read_mission(mission_path)
    findings = check_mission(mission, config, vehicle=vehicle)
    errors = sum(f.severity == "error" for f in findings)
    warnings_ = len(findings) - errors
    who = vehicle or config.vehicle.profile
    if as_json:
        emit_json(
            {
                "file": str(mission_path),
                "vehicle": who,
                "errors": errors,
                "warnings": warnings_,
                "findings": [f.as_dict() for f in findings],
            }
        )
    else:
        for line in findings_text(findings):
            click.echo(line)
        click.echo(f"{mission_path}: {errors} error(s), {warnings_} warning(s) for the {who} vehicle")
    if errors:
        raise DomainError(f"the {who} vehicle will not fly {mission_path} as written: {errors} error(s)")


def findings_text(findings: list[Finding]) -> list[str]:
    """One line per kind of finding: its severity, the items it concerns and what happens."""
    groups: dict[tuple[str, str, str], list[int | None]] = {}
    for f in findings:
        groups.setdefault((f.severity, f.code, f.message), []).append(f.seq)
    lines = []
    for (severity, _code, message), seqs in groups.items():
        items = [s for s in seqs if s is not None]
        if not items:
            where = "mission"
        elif len(items) <= 6:
            where = (
                "item " + ", ".join(map(str, items))
                if len(items) == 1
                else "items " + ", ".join(map(str, items))
            )
        else:
            where = f"items {', '.join(map(str, items[:5]))} and {len(items) - 5} more"
        lines.append(f"{severity:<7}  {where}: {message}")
    return lines


#: The commands of this module, registered on the group by :mod:`cli.main`.
COMMANDS = (plan, info, convert, evaluate, replay, check)
