"""The ``forceguide`` command.

    forceguide config show [--config FILE] [--json]   the effective configuration + geometry
    forceguide config docs [--out FILE]               docs/parameters.md from the schema
    forceguide config defaults [--out FILE]           examples/default.toml from the schema
    forceguide replay IN.csv --out OUT.csv [--config FILE] [--allow-nonfinite]
    forceguide replay --bag DIR --out OUT.csv [--config FILE] [--joint-states-topic T] [--scan-topic T]
    forceguide demo [--out DIR] [--recording FILE] [--config FILE]
    forceguide bench [--json]
    forceguide sim push-test|path|corridor [--seed N] [--out DIR] [--json] [--video FILE] [--bag DIR]
    forceguide sim corridor [--layout K | --all [--seeds N] | --random N | --thesis-figures | --ways]
                            [--person walker|blindfolded|sighted] [--person-param K=V] [--no-shared-control]
    forceguide ros up|sim|watch|params|record ...     ROS 2 (pip install 'forceguide[ros]')
    forceguide sweep SPEC.toml [--out DIR] [--backend local|ray] [--workers N] [--dry-run]

Bad input (a configuration or recording error, a missing file) prints one message on stderr
naming the problem and exits with status 2, without a traceback.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from forceguide import config as config_module
from forceguide.cli_sim import sim_group
from forceguide.cli_support import CONFIG_OPTION, InputError, user_errors
from forceguide.config import config_from_mapping, load_config

__all__ = ["main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="forceguide")
def main() -> None:
    """Force guidance of AZIMUT-3 (Fremy 2011): configuration, replay, demo, benchmarks."""


# ------------------------------------------------------------------------------------ config


@main.group("config")
def config_group() -> None:
    """Inspect the configuration and regenerate its documents."""


@config_group.command("show")
@CONFIG_OPTION
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@user_errors
def config_show(config_path: str | None, as_json: bool) -> None:
    """Print the whole effective configuration, with the geometry table."""
    cfg = load_config(config_path)
    cfg.to_params()  # the core must accept it too
    if as_json:
        document = {"config_file": str(cfg.path) if cfg.path else None,
                    "parameters": cfg.to_dict(), "geometry": cfg.geometry_table()}
        click.echo(json.dumps(document, indent=2))
        return
    click.echo(f"# forceguide configuration: {cfg.path or 'defaults (table 4.2 + chosen values)'}")
    for section, values in cfg.to_dict().items():
        click.echo(f"\n[{section}]")
        for key, value in values.items():
            p = config_module.PARAMS[f"{section}.{key}"]
            click.echo(f"{key:<22} = {_shown(value):<28} [{p.unit}]  ({p.source})")
    click.echo("")
    click.echo("\n".join(geometry_lines(cfg.geometry_table())))


def _shown(value) -> str:
    return config_module.format_value(tuple(value) if isinstance(value, list) else value)


def geometry_lines(table: dict) -> list[str]:
    """The geometry table as text: one row per wheel in the wheel order."""
    lines = ["# geometry: steering axis A_i, contact offset l_arm along the axle (robot frame, "
             "x forward, y left)",
             f"{'wheel':<15} {'axis_x [m]':>10} {'axis_y [m]':>10} {'alpha [deg]':>11} "
             f"{'l_arm [m]':>9} {'arm_side':>8} {'steer range [deg]':>18}"]
    for w in table["wheels"]:
        steer = f"[{w['steer_min_deg']:g}, {w['steer_max_deg']:g}]"
        lines.append(f"{w['index']} {w['name']:<13} {w['axis_x']:>10.4f} {w['axis_y']:>10.4f} "
                     f"{w['alpha_deg']:>11g} {w['l_arm']:>9.4f} {w['arm_side']:>+8d} {steer:>18}")
    lines.append(f"wheel radius {table['wheel_radius']:g} m")
    return lines


def _write_or_print(text: str, out: str | None) -> None:
    if out:
        Path(out).write_text(text, encoding="utf-8")
        click.echo(f"wrote {out}")
    else:
        click.echo(text, nl=False)


@config_group.command("docs")
@click.option("--out", type=click.Path(dir_okay=False), help="File to write (default: stdout).")
@user_errors
def config_docs(out: str | None) -> None:
    """Print (or write) docs/parameters.md, generated from the schema."""
    _write_or_print(config_module.parameters_markdown(), out)


@config_group.command("defaults")
@click.option("--out", type=click.Path(dir_okay=False), help="File to write (default: stdout).")
@user_errors
def config_defaults(out: str | None) -> None:
    """Print (or write) the defaults as a commented TOML file (examples/default.toml)."""
    _write_or_print(config_module.default_toml(), out)


# ------------------------------------------------------------------------------------ replay


@main.command("replay")
@click.argument("in_csv", type=click.Path(dir_okay=False), required=False)
@click.option("--bag", "bag_path", type=click.Path(), default=None,
              help="Replay a rosbag2 bag (folder, .mcap or .db3) instead of a CSV: its "
                   "/joint_states and /scan.")
@click.option("--out", "out_csv", type=click.Path(dir_okay=False), required=True,
              help="Output CSV (written atomically).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML file over the defaults (table 4.2). With --bag, default: the "
                   "configuration stored in the bag, if any.")
@click.option("--joint-states-topic", default="/joint_states", show_default=True,
              help="With --bag: the sensor_msgs/JointState topic (steer_0..3, wheel_0..3).")
@click.option("--scan-topic", default=None,
              help="With --bag: the sensor_msgs/LaserScan topic (default: /scan if present).")
@click.option("--ticks-from", "ticks_topic", default=None,
              help="With --bag: replay only the joint states a live controller answered (the "
                   "stamps of its /wheel_commands): the replay then runs its very ticks.")
@click.option("--allow-nonfinite", is_flag=True,
              help="Pass NaN/inf wheel values to the controller (it flags the frame and stops) "
                   "instead of rejecting the input.")
@user_errors
def replay_command(in_csv: str | None, bag_path: str | None, out_csv: str, config_path: str | None,
                   joint_states_topic: str, scan_topic: str | None, ticks_topic: str | None,
                   allow_nonfinite: bool) -> None:
    """Replay a recording of wheel states (IN_CSV, or a rosbag2 bag with --bag) through the
    controller."""
    if (in_csv is None) == (bag_path is None):
        raise InputError("give a recording: IN_CSV or --bag DIR (one of them)")
    if bag_path is None:
        if joint_states_topic != "/joint_states" or scan_topic is not None or ticks_topic:
            raise InputError("--joint-states-topic, --scan-topic and --ticks-from apply to "
                             "--bag only")
        from forceguide.replay import replay

        cfg = load_config(config_path)
        summary = replay(in_csv, out_csv, cfg, allow_nonfinite=allow_nonfinite)
        click.echo(f"{in_csv} -> {out_csv}: {summary.one_line()}")
    else:
        from forceguide.bag import replay_bag

        done = replay_bag(bag_path, out_csv, load_config(config_path) if config_path else None,
                          joint_states_topic=joint_states_topic, scan_topic=scan_topic,
                          allow_nonfinite=allow_nonfinite, ticks_topic=ticks_topic)
        cfg, summary = done.config, done.summary
        click.echo(f"{bag_path} -> {out_csv}: {summary.one_line()}; {done.scans} scans; "
                   f"configuration: {done.config_source}")
        for note in done.warnings:
            click.echo(f"warning: {note}", err=True)
    configured = cfg.estimator.sample_rate_hz
    if math.isfinite(summary.sample_rate_hz) and abs(summary.sample_rate_hz / configured - 1) > 0.1:
        click.echo(f"warning: the recording runs at {summary.sample_rate_hz:.0f} Hz but the filters' "
                   f"normalised cutoffs assume estimator.sample_rate_hz = {configured:g} Hz", err=True)


# -------------------------------------------------------------------------------------- demo


@main.command("demo")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="runs/demo",
              show_default=True, help="Folder for replay.csv and demo.png.")
@click.option("--recording", type=click.Path(dir_okay=False), default=None,
              help="Recording to replay (default: examples/recording_push_turn_release.csv).")
@CONFIG_OPTION
@user_errors
def demo_command(out_dir: str, recording: str | None, config_path: str | None) -> None:
    """Replay the shipped push-turn-release recording; print a summary and plot it."""
    from forceguide.demo import run_demo

    run_demo(out_dir, recording=recording, config=load_config(config_path), echo=click.echo)


# ------------------------------------------------------------------------------------- bench


@main.command("bench")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@click.option("--no-ros", is_flag=True, help="Skip the ROS 2 graph's latency (about 10 s).")
@click.option("--sweep", is_flag=True,
              help="Also the sweeps' throughput: corridor trials per minute, 1 and 2 workers (~1 min).")
@click.option("--sim", is_flag=True,
              help="Also the simulation's speed: real-time factors of the corridor, push test and "
                   "path, their growth with obstacles and beams, a worker's peak memory, and the "
                   "sweeps' throughput (~2 min).")
@user_errors
def bench_command(as_json: bool, no_ros: bool, sweep: bool, sim: bool) -> None:
    """Benchmarks: ns per control tick in C++ and through Python, the planner, and the ROS 2
    graph's latency (figures, not pass/fail)."""
    from forceguide import bench

    results = bench.run(json_output=as_json, ros=not no_ros, sweep=sweep, sim=sim)
    if as_json:
        click.echo(json.dumps(results, indent=2, default=str))
    else:
        for key, value in _flatten(results or {}):
            click.echo(f"{key}: {value:.6g}" if isinstance(value, float) else f"{key}: {value}")


def _flatten(tree: dict, prefix: str = ""):
    """(dotted.key, leaf value) pairs of a nested dict."""
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


# ------------------------------------------------------------------------------------- sweep


@main.command("calibrate")
@click.option("--recording", type=click.Path(dir_okay=False, exists=True), default=None,
              help="A robot's recording (the replay's CSV) with the known wrench at P in the "
                   "columns fx_known, fy_known, tz_known. Default: known pushes in simulation.")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default="calibration.toml",
              show_default=True, help="TOML file to write ([estimator] rho); load it with --config.")
@click.option("--seed", type=int, default=0, show_default=True, help="Simulation seed.")
@click.option("--slew", is_flag=True,
              help="Also fit the tyre fight of a moving ICR (estimator.slew_mass, slew_relaxation) "
                   "from unloaded turns in simulation, at the fitted rho.")
@click.option("--fight", "push_fights", is_flag=True,
              help="Also fit the fights of a push at speed (estimator.load_fight, creep_damping) "
                   "from known pushes on rolling wheels in simulation, at the fitted rho.")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@CONFIG_OPTION
@user_errors
def calibrate_command(recording, out_path, seed, slew, push_fights, as_json, config_path) -> None:
    """Fit rho, the contacts' lateral/rolling stiffness ratio of the estimator's statics G (and,
    with --slew, the tyre fight of a moving ICR; with --fight, the fights of a push at speed)."""
    from forceguide import calibrate as cal
    from forceguide import calibrate_fight as cf
    from forceguide import calibrate_slew as cs

    cfg = load_config(config_path)
    try:
        if recording is not None:
            samples, source = cal.samples_from_recording(recording, cfg), f"the recording {recording}"
        else:
            samples, source = cal.samples_from_simulation(cfg, seed=seed), f"simulated known pushes (seed {seed})"
        params = cfg.to_params()
        result = cal.fit_rho(samples, params.geometry, params.estimator.rho, source)
        fight = pushed = None
        document = cfg.to_dict()
        document.setdefault("estimator", {})["rho"] = result.rho
        at_rho = config_from_mapping(document)
        if slew:
            fight = cs.fit_slew(cs.slew_samples_from_simulation(at_rho, seed=seed), at_rho,
                                f"simulated unloaded turns (seed {seed})")
        if push_fights:
            pushed = cf.fit_fight(cf.fight_samples_from_simulation(at_rho, seed=seed), at_rho,
                                  f"simulated pushes on rolling wheels (seed {seed})")
    except cal.CalibrationError as exc:
        raise InputError(str(exc)) from exc
    extra = (cs.slew_toml(fight) if fight is not None else "") + (cf.fight_toml(pushed) if pushed is not None else "")
    written = cal.write_toml(result, out_path, extra)
    if as_json:
        out = {**result.as_dict(), "out": str(written)}
        if fight is not None:
            out["slew"] = fight.as_dict()
        if pushed is not None:
            out["fight"] = pushed.as_dict()
        click.echo(json.dumps(out, indent=2))
    else:
        lines = list(cal.describe(result))
        lines += list(cs.describe_slew(fight)) if fight is not None else []
        lines += list(cf.describe_fight(pushed)) if pushed is not None else []
        for line in lines:
            click.echo(line)
        click.echo(f"wrote {written} (use it with --config)")


@main.command("sweep")
@click.argument("spec_path", metavar="SPEC.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: runs/sweeps/<name>); rerunning into it skips "
                   "finished trials.")
@click.option("--backend", type=click.Choice(["local", "ray"]), default="local", show_default=True,
              help="local: a process pool on this machine; ray: a Ray cluster.")
@click.option("--address", default=None,
              help="With --backend ray: the cluster (e.g. auto, ray://head:10001); default: a "
                   "local Ray instance on 127.0.0.1.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Parallel trials (default: every core).")
@click.option("--no-report", is_flag=True, help="Only results.csv, no report.md.")
@click.option("--dry-run", is_flag=True, help="Check the spec and count the trials; run nothing.")
@user_errors
def sweep_command(spec_path, out_dir, backend, address, workers, no_report, dry_run) -> None:
    """Run a sweep of simulated trials (see examples/sweep.toml and docs/sweeps.md)."""
    from forceguide.experiments.sweep import (DRY_RUN_LISTING, SpecError, finished, load_spec,
                                              run_sweep, trial_count, trials)

    try:
        spec = load_spec(spec_path)
    except SpecError as exc:
        raise InputError(str(exc)) from exc
    out = Path(out_dir) if out_dir else Path("runs") / "sweeps" / spec.name
    if dry_run:
        count = trial_count(spec)
        if count > DRY_RUN_LISTING:  # counted, not listed: a rerun skips the finished ones anyway
            click.echo(f"sweep {spec.name}: {spec.scenario}, {count} trials (more than "
                       f"{DRY_RUN_LISTING}: those finished in {out} are not counted)")
            return
        todo = trials(spec)
        done = finished(out, todo) if out.exists() else {}
        click.echo(f"sweep {spec.name}: {spec.scenario}, {count} trials "
                   f"({count - len(done)} to run, {len(done)} finished in {out})")
        return
    try:
        summary = run_sweep(spec, out, backend=backend, workers=workers, address=address,
                            report=not no_report)
    except ValueError as exc:
        raise InputError(str(exc)) from exc
    click.echo(summary.one_line())
    click.echo(f"  results: {out / 'results.csv'}" + ("" if no_report else f"; report: {out / 'report.md'}"))
    if summary.interrupted:
        raise SystemExit(130)


main.add_command(sim_group)


def _add_ros_group() -> None:
    """``forceguide ros ...`` (its commands import rclpy only when they run)."""
    from forceguide.ros.cli import ros_group

    main.add_command(ros_group)


_add_ros_group()

if __name__ == "__main__":
    main()
