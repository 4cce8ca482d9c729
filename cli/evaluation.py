"""The evaluation verbs: evaluate, replay and check any mission file or campaign folder (thin
layers over the library)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

# Only light modules at the top (``check`` must not wait for scipy or matplotlib); each command
# imports the library modules it uses.
from auvmission.config_file import load_config
from auvmission.enums import ObservationMode, Profile, SonarLegs
from auvmission.limits import CHECK_REPLAY_RUNS, MAX_MONTE_CARLO_SAMPLES, MAX_REPLAY_RUNS

if TYPE_CHECKING:
    from auvmission.calibration import ReplayReport
    from auvmission.campaign_folder import CampaignFolder
    from auvmission.findings import Finding
    from auvmission.timeline import Timeline
from cli.net import NetCommand
from cli.options import (
    MISSION_OR_CAMPAIGN,
    DomainError,
    GivenPath,
    area_option,
    campaign_folder_of,
    config_option,
    emit_json,
    handle_errors,
    json_option,
    need_area,
    output_option,
    output_pending,
    progress_bar,
)

#: The files ``evaluate -o`` and ``replay -o`` write.
EVALUATE_FILES = ("certainty.png", "certainty.asc", "certainty.prj")
REPLAY_FILES = ("replay.png", "replay-run0.png", "calibration.png", "replay.json")
#: Replays of ``replay`` without ``--runs`` and ``--check`` (a quick look at the calibration).
DEFAULT_REPLAY_RUNS = 1000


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
@output_option("Write certainty.png and certainty.asc/.prj here (all together or none).")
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

    folder = campaign_folder_of(mission_path, config_path)
    if folder is None:
        area_file = need_area(area_path)
        config = load_config(config_path)
        mission = read_mission(mission_path)
        area = read_area(area_file)
    elif area_path is not None:
        folder = dataclasses.replace(folder, area=read_area(area_path))
    if out_dir is not None:
        from auvmission.survey import SURVEY_FILES

        destination.check_folder(out_dir, EVALUATE_FILES)
        destination.check_beside_plan(out_dir, EVALUATE_FILES, SURVEY_FILES, "evaluate")
        output_pending(out_dir)
    with progress_bar("Monte Carlo") as bar:
        if folder is not None:
            cmap, projection, timeline = evaluate_folder(
                folder, observations=observations, sonar_mode=sonar_mode, samples=samples, progress=bar
            )
        else:
            cmap, projection, timeline = evaluate_mission(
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
    # the items the map's timeline could not fly as the vehicle does, as replay and info say them
    # (found by an audit: a skipped NAV_SPLINE_WAYPOINT put 5.4 % of the cells below C unsaid)
    for seq, why in timeline.notes:
        click.echo(f"Warning: {_item_name(timeline, seq, folder)}: {why}", err=True)


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=MISSION_OR_CAMPAIGN)
@area_option
@config_option
@click.option(
    "--runs",
    type=click.IntRange(1, MAX_REPLAY_RUNS),
    default=None,
    help=f"Replays to fly (at most {MAX_REPLAY_RUNS:,}; default {DEFAULT_REPLAY_RUNS:,}, and "
    f"{CHECK_REPLAY_RUNS:,} with --check: the acceptance replay a plan keeps its margin for).",
)
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the simulated drift."
)
@click.option(
    "--workers",
    type=click.IntRange(1, 1024),
    default=None,
    help="Processes to use (default, and at most: all cores; the result does not depend on it).",
)
@click.option(
    "--check",
    "do_check",
    is_flag=True,
    help="Exit 1 when the mission breaks its requirement (MinRatio, max_sigma_m, budget).",
)
@click.option(
    "--along-track",
    is_flag=True,
    help="Sample the navigation error along the track too: a cell is seen only abeam of the "
    "vehicle's true track within a line (the maps, as the paper, take the error across it).",
)
@output_option("Write replay.png, replay-run0.png, calibration.png and replay.json here (all or none).")
@json_option
@handle_errors
def replay(
    mission_path: Path,
    area_path: Path,
    config_path: Path | None,
    runs: int | None,
    seed: int,
    workers: int | None,
    do_check: bool,
    along_track: bool,
    out_dir: Path | None,
    as_json: bool,
) -> None:
    """Fly MISSION over AREA many times with simulated drift and GPS fixes, and compare the
    result with the planner's correlated and independent predictions."""
    from auvmission import destination, outputs, report
    from auvmission import replay as rp
    from auvmission.area import read_area
    from auvmission.calibration import replay_report
    from auvmission.campaign_folder import folder_timeline, sortie_budget_problems, warn_unseen_sorties
    from auvmission.certainty import warn_if_unseen
    from auvmission.formats import read_mission
    from auvmission.pictures import calibration_png, certainty_png

    if runs is None:
        runs = CHECK_REPLAY_RUNS if do_check else DEFAULT_REPLAY_RUNS
    folder = campaign_folder_of(mission_path, config_path)
    if folder is None:
        area_file = need_area(area_path)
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
        flying: dict[str, Any] = {
            "runs": runs,
            "seed": seed,
            "workers": workers,
            "progress": bar,
            "along_track": along_track,
        }
        if folder is not None:
            timeline, projection, missions = folder_timeline(dataclasses.replace(folder, area=area))
            area_xy = projection.project(area)
            result = rp.replay_timeline(timeline, area_xy, config, **flying)
            warn_if_unseen(result.evaluation, area, area_xy, timeline, missions)
            warn_unseen_sorties(folder, result.evaluation.looks.leg, timeline)
        else:
            result = rp.replay_mission(mission, area, config, **flying)
    if folder is None:
        replayed = replay_report(result, config, items=len(mission))
    else:  # the budgets are each sortie's, transits counted; the rest is the whole area's
        replayed = replay_report(result, config, budgets=False, more_broken=sortie_budget_problems(folder))
    if out_dir is not None:
        one = result.first_run.astype(float)
        files: dict[str, str | bytes] = {
            "replay.png": certainty_png(result.as_map(), title=f"replay of {runs} runs"),
            "replay-run0.png": certainty_png(result.as_map(one, "run 0"), title="run 0: detected cells"),
            "calibration.png": calibration_png(replayed.calibration, runs=runs),
            "replay.json": report.dumps(replayed.to_dict()),
        }
        outputs.write_files(out_dir, files, done=lambda: output_pending(out_dir, written=True))
    if as_json:
        emit_json(replayed.to_dict())
    else:
        click.echo(_replay_text(replayed, checked=do_check))
    for seq, why in result.timeline.notes:
        click.echo(f"Warning: {_item_name(result.timeline, seq, folder)}: {why}", err=True)
    if do_check and replayed.broken:
        raise DomainError("the mission breaks its requirement: " + "; ".join(replayed.broken))


def _item_name(timeline: Timeline, seq: int, folder: CampaignFolder | None) -> str:
    """``item N``, or of a campaign folder's sorties flown one after another, ``sortie-NN item
    N`` in the sortie's own numbering (found by an audit: "item 32" of 14-item sorties)."""
    if folder is None or not timeline.seq_starts:
        return f"item {seq}"
    k, own = timeline.item_of(seq)
    return f"{folder.sortie_paths[k].parent.name} item {own}"


def _replay_text(replayed: ReplayReport, *, checked: bool) -> str:
    """The replay against the predictions, as text: coverage, holes, calibration and the check
    (``checked``: asked for with ``--check``; else the requirement's verdict, which exits 0)."""
    r = replayed.replay
    cell_m = r.evaluation.workspace.cell_m
    frac = r.detected_fraction
    timeline = r.timeline
    lines = [
        f"{r.runs} replays, {len(r.probability)} cells of {cell_m[0]:g} m x {cell_m[1]:g} m",
        f"empirical mean P(Z >= Dmin) = {r.mean:.3%}, MinRatio = {r.min_ratio:.3%}",
        f"area detected per run: mean {float(frac.mean()):.3%}, 5th percentile {r.detected_p05:.3%}, "
        f"worst {float(frac.min()):.3%}",
        f"holes per run {r.holes_per_run:.2f}, largest {r.largest_hole_max_m2:.0f} m2; "
        f"max sigma {r.max_sigma_m:.2f} m, "
        f"longest between fixes {timeline.max_time_between_fixes_s():.0f} s, "
        f"{timeline.duration_s / 3600:.2f} h, {r.energy_wh:.0f} Wh",
    ]
    if r.along_track:
        lines.append(
            "the error along the track sampled too (--along-track): not in the maps, which the "
            "calibration compares with"
        )
    lines.append("Calibration   predicted mean  replay mean   |diff| per cell  MC noise")
    for name, t in replayed.calibration.items():
        lines.append(
            f"{name:<12}  {t.predicted_mean:14.4%}  {r.mean:11.4%}  {t.mean_abs_difference:15.2e}  "
            f"{t.monte_carlo_mad:8.2e}"
        )
    lines.append("Reliability (correlated | independent): predicted bin -> cells, observed frequency")
    for name, t in replayed.calibration.items():
        for b in t.reliability:
            lines.append(
                f"  {name:<11} [{b.predicted_from:.4f}, {b.predicted_to:.4f}): {b.cells:7d} cells, "
                f"predicted {b.predicted_mean:.5f}, observed {b.observed_mean:.5f}"
            )
    if checked:
        lines.append("check: " + ("passed" if replayed.passed else "FAILED: " + "; ".join(replayed.broken)))
    else:  # found by an audit: "check: FAILED" with exit 0, when no check was asked for
        verdict = "met" if replayed.passed else "not met: " + "; ".join(replayed.broken)
        lines.append(f"requirement: {verdict} (`--check` exits 1 when it is not)")
    return "\n".join(lines)


@click.command(cls=NetCommand)
@click.argument("mission_path", metavar="MISSION", type=GivenPath(dir_okay=False, path_type=Path))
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
    there is an error (the vehicle will not fly the mission as written, or flies it and its sonar
    records nothing), 0 with warnings only."""
    from auvmission.check import check_mission
    from auvmission.formats import read_mission

    config = load_config(config_path)
    mission = read_mission(mission_path, warn_unnumbered=False)  # its error says it once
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
        raise DomainError(check_failure(findings, who, mission_path))


#: Error findings of a mission the vehicle flies as written although the survey records nothing.
RECORDS_NOTHING = frozenset({"no-logging"})


def check_failure(findings: list[Finding], who: str, mission_path: Path) -> str:
    """The one line of a failed check: the vehicle will not fly the mission as written, or flies
    it and its sonar records nothing (``RECORDS_NOTHING``), or both; or, when the only error is
    that the mission could not be flown here (``not-modelled``: a frame no timeline flies, a
    terrain frame without the bathymetry), that its flight was not checked."""
    codes = {f.code for f in findings if f.severity == "error"}
    errors = sum(f.severity == "error" for f in findings)
    silent = bool(codes & RECORDS_NOTHING)
    if codes == {"not-modelled"}:  # found by an audit: it blamed the vehicle for our own limit
        return f"{mission_path} could not be flown here, so its flight was not checked: {errors} error(s)"
    if codes - RECORDS_NOTHING:
        what = f"the {who} vehicle will not fly {mission_path} as written"
        what += ", and its sonar would record nothing" if silent else ""
    else:
        what = f"the {who} vehicle would fly {mission_path}, but its sonar would record nothing"
    return f"{what}: {errors} error(s)"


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
COMMANDS = (evaluate, replay, check)
