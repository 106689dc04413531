"""``forceguide sim ...``: the closed-loop scenarios of the thesis (push-test, estimator-grid,
path, corridor), each a thin call into forceguide.experiments."""
from __future__ import annotations

import importlib
import json
from pathlib import Path

import click

from forceguide.cli_support import CONFIG_OPTION, InputError, user_errors
from forceguide.config import load_config

__all__ = ["sim_group"]


@click.group("sim")
def sim_group() -> None:
    """Closed-loop simulations of the thesis's trials: AZIMUT-3 in MuJoCo, pushed by people."""


def scenario_options(command):
    """Options every scenario takes."""
    for option in reversed([
        click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
                     help="Run folder (default: runs/<scenario>)."),
        click.option("--seed", type=int, default=0, show_default=True,
                     help="Seed of every random draw: same seed, same run."),
        click.option("--json", "as_json", is_flag=True, help="Print summary.json to stdout."),
        click.option("--video", type=click.Path(dir_okay=False), default=None,
                     help="Also render the run as an animation (.gif or .mp4)."),
        click.option("--bag", "bag_dir", type=click.Path(file_okay=False), default=None,
                     help="Also log the run as a rosbag2 bag (MCAP) in this new folder "
                          "(docs/bags.md); replay it with `forceguide replay --bag`."),
        CONFIG_OPTION,
    ]):
        command = option(command)
    return command


def _run_scenario(module: str, scenario: str, out_dir, seed, as_json, video, config_path, bag_dir,
                  **options):
    from forceguide.experiments import runs

    cfg = load_config(config_path)
    if bag_dir is not None:
        options["bag"] = Path(bag_dir)
    run = importlib.import_module(f"forceguide.experiments.{module}").run
    try:
        result = run(runs.run_dir(out_dir, scenario), config=cfg, seed=seed,
                     video=Path(video) if video else None, progress=not as_json, **options)
    except ValueError as exc:  # a scenario's own option check (e.g. an impossible duration)
        raise InputError(str(exc)) from exc
    if as_json:
        click.echo(json.dumps(runs.jsonable(result.summary), indent=2))
    else:
        click.echo(result.text)
        click.echo(f"wrote {result.out_dir}")


@sim_group.command("push-test")
@scenario_options
@user_errors
def sim_push_test(out_dir, seed, as_json, video, bag_dir, config_path) -> None:
    """Estimator vs ground truth under scripted pushes (thesis fig. 4.13)."""
    _run_scenario("push_test", "push-test", out_dir, seed, as_json, video, config_path, bag_dir)


@sim_group.command("estimator-grid")
@scenario_options
@user_errors
def sim_estimator_grid(out_dir, seed, as_json, video, bag_dir, config_path) -> None:
    """What the estimator sees, in open loop: every mode, motion state and push (a heat map)."""
    if bag_dir is not None:
        raise InputError("estimator-grid writes no bag: it is many short open-loop runs")
    _run_scenario("estimator_grid", "estimator-grid", out_dir, seed, as_json, video, config_path, None)


@sim_group.command("path")
@scenario_options
@user_errors
def sim_path(out_dir, seed, as_json, video, bag_dir, config_path) -> None:
    """The 5 m path, with the estimated and with the true wrench (thesis section 4.6.1); --bag
    logs the first run (the estimate's)."""
    _run_scenario("path_following", "path", out_dir, seed, as_json, video, config_path, bag_dir)


@sim_group.command("corridor")
@scenario_options
@click.option("--layout", type=click.IntRange(0, 19), default=None,
              help="Obstacle layout 0..19 (3 of 6 positions); default: drawn from --seed.")
@click.option("--all", "all_layouts", is_flag=True, help="Run the 20 layouts and print a table.")
@click.option("--seeds", type=click.IntRange(min=1), default=1, show_default=True,
              help="With --all: seeds per layout.")
@click.option("--random", "random_n", type=click.IntRange(min=1), default=None, metavar="N",
              help="Run N corridors drawn at random from --seed (width, obstacle count, sizes, "
                   "positions); each run's summary records the obstacles and whether a way "
                   "exists for the real footprint.")
@click.option("--thesis-figures", is_flag=True,
              help="Figs. 4.17-4.19: three chosen layouts and people, three figures.")
@click.option("--ways", is_flag=True,
              help="Only the lattice search: which of the 20 layouts have a collision-free way "
                   "for the real footprint (no simulation).")
@click.option("--person", type=click.Choice(["walker", "blindfolded", "sighted", "adversarial"]),
              default=None,
              help="The person: walker (blindfolded, spring-damper arm, pushes toward the far "
                   "end; the default), blindfolded (straight ahead in the robot frame, before "
                   "issue 12), sighted (walks the lattice's path), adversarial (shoves toward "
                   "the obstacles and jerks the handle).")
@click.option("--person-param", "person_params", multiple=True, metavar="KEY=VALUE",
              help="A parameter of the person (repeatable), e.g. speed=0.3, give_up_after=5.")
@click.option("--time-limit", type=click.FloatRange(min=0.0, min_open=True), default=None,
              help="Simulated seconds per run before it counts as stopped (default 40).")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="With --all or --random: runs in parallel processes.")
@click.option("--no-figures", is_flag=True, help="With --random: no figure per corridor.")
@click.option("--no-shared-control", "no_shared_control", is_flag=True,
              help="Ablation: no obstacle avoidance.")
@click.option("--sensor-noise", is_flag=True,
              help="Encoder noises on every steering angle and wheel speed (1 mrad, 0.05 rad/s).")
@click.option("--fault", "fault_specs", multiple=True, metavar="KIND@START[+DUR][=VALUE][/WHEEL]",
              help="Inject a fault (repeatable), e.g. laser_blind@3, torque_bias@2=1.0/0, "
                   "wheel_stall@4/2; kinds: laser_dropout, laser_blind, laser_inf, torque_stuck, "
                   "torque_bias, torque_noise, angle_noise, angle_glitch, speed_noise, "
                   "speed_glitch, dt_jitter, wheel_stall. The summary says what the controller "
                   "flagged and how long it took to stop.")
@user_errors
def sim_corridor(out_dir, seed, as_json, video, bag_dir, config_path, layout, all_layouts, seeds,
                 random_n, thesis_figures, ways, person, person_params, time_limit, workers,
                 no_figures, no_shared_control, sensor_noise, fault_specs) -> None:
    """The blindfolded obstacle course (thesis section 4.6.2, fig. 4.17)."""
    from forceguide.experiments import corridor, corridor_batches, runs

    modes = [name for name, on in (("--all", all_layouts), ("--random", random_n is not None),
                                   ("--thesis-figures", thesis_figures), ("--ways", ways)) if on]
    if len(modes) > 1:
        raise InputError(f"{' and '.join(modes)} are different runs: give one")
    options: dict = {}
    if person is not None:
        options["person"] = person
    if person_params:
        options["pusher"] = _person_params(person_params)
    if time_limit is not None:
        options["time_limit"] = time_limit
    if sensor_noise:
        from forceguide.sim import SimParams
        options["sim"] = SimParams().with_sensor_noise()
    if fault_specs:
        from forceguide.sim.faults import parse_fault
        try:
            options["faults"] = tuple(parse_fault(s) for s in fault_specs)
        except ValueError as exc:
            raise InputError(str(exc)) from exc
    if ways:
        if layout is not None or video or bag_dir or options:
            raise InputError("--ways runs no simulation: it takes only --config and --json")
        rows = corridor.way_table(_platform_spec(config_path))
        if as_json:
            click.echo(json.dumps(runs.jsonable({"layouts": rows}), indent=2))
        else:
            click.echo("layout  positions  way   reason           search [ms]")
            for r in rows:
                click.echo(f"{r['layout']:>6}  {'-'.join(map(str, r['positions'])):>9}  "
                           f"{'yes' if r['way_exists'] else 'no':<4}  {r['reason']:<16} "
                           f"{1e3 * r['seconds']:>8.1f}")
            click.echo(f"a way through {sum(r['way_exists'] for r in rows)} of {len(rows)} layouts")
        return
    if all_layouts or random_n is not None or thesis_figures:
        what = modes[0]
        if layout is not None or video or bag_dir:
            raise InputError(f"{what} runs several trials: it takes neither --layout, --video nor --bag")
        try:
            if all_layouts:
                result = corridor_batches.run_all(runs.run_dir(out_dir, "corridor-all"),
                                          config=load_config(config_path), seeds=seeds,
                                          shared_control=not no_shared_control,
                                          progress=not as_json, workers=workers, **options)
            elif random_n is not None:
                result = corridor_batches.run_random(runs.run_dir(out_dir, "corridor-random"), random_n,
                                             config=load_config(config_path), seed=seed,
                                             shared_control=not no_shared_control,
                                             progress=not as_json, workers=workers,
                                             figures=not no_figures, **options)
            else:
                if "person" in options or "pusher" in options:
                    raise InputError("--thesis-figures chooses the people itself: no --person "
                                     "or --person-param")
                result = corridor_batches.thesis_figures(runs.run_dir(out_dir, "corridor-thesis"),
                                                 config=load_config(config_path), seed=seed,
                                                 shared_control=not no_shared_control,
                                                 progress=not as_json, **options)
        except (TypeError, ValueError) as exc:  # a bad person parameter or option
            raise InputError(str(exc)) from exc
        click.echo(json.dumps(runs.jsonable(result.summary), indent=2) if as_json else result.text)
        return
    try:
        corridor.person_params(options.get("person"), options.get("pusher"))
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc)) from exc
    _run_scenario("corridor", "corridor", out_dir, seed, as_json, video, config_path, bag_dir,
                  layout=layout, shared_control=not no_shared_control, **options)


def _person_params(pairs) -> dict:
    """KEY=VALUE pairs as a dict; values read as JSON (numbers, true/false), else strings."""
    out = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--person-param takes KEY=VALUE, got {pair!r}")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        out[key.strip()] = value
    return out


def _platform_spec(config_path):
    from forceguide.sim.model import platform_spec

    return platform_spec(load_config(config_path))
