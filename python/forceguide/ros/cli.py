"""``forceguide ros``: the ROS 2 graph, the simulator bridge, parameters and recording.

    forceguide ros up [--sim] [--params FILE] [--config FILE] [--network] [--duration S]
    forceguide ros sim [--layout K] [--seed N] [--person blindfolded|none] [--episode S]
    forceguide ros params [--config FILE] [--out FILE]
    forceguide ros record DIR [--duration S] [--topic T ...]
    forceguide ros watch [--rate HZ]

DDS discovery stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) unless
``--network`` is given, for a robot's own network.
"""
from __future__ import annotations

import click

from forceguide.cli_support import CONFIG_OPTION, user_errors

__all__ = ["ros_group"]

NETWORK_OPTION = click.option(
    "--network", "allow_network", is_flag=True,
    help="Let DDS discovery leave this machine (keeps ROS_AUTOMATIC_DISCOVERY_RANGE, SUBNET if "
         "unset). Default: loopback only.")
DURATION_OPTION = click.option("--duration", type=float, default=None,
                               help="Stop after this many seconds (default: until Ctrl-C).")


def _configuration_options(params_help: str):
    """--params FILE (ROS YAML) and --config FILE (TOML): the configuration a command uses."""
    def decorate(command):
        command = CONFIG_OPTION(command)
        return click.option("--params", "params_file", default=None, help=params_help,
                            type=click.Path(dir_okay=False, exists=True))(command)
    return decorate



@click.group("ros")
def ros_group() -> None:
    """ROS 2: the annex-B node graph, the MuJoCo bridge, parameters, recording."""


def _sim_options(command):
    for option in reversed([
        click.option("--layout", type=int, default=1, show_default=True,
                     help="Corridor layout K (0..19) of the simulated world."),
        click.option("--seed", type=int, default=0, show_default=True,
                     help="Seed of the first episode (+1 for each next one)."),
        click.option("--person", type=click.Choice(["blindfolded", "none"]), default="blindfolded",
                     show_default=True, help="Who pushes: a blindfolded pusher, or nobody."),
        click.option("--episode", "episode_seconds", type=float, default=30.0, show_default=True,
                     help="Seconds before the world resets (also at the end line or a collision)."),
        click.option("--subscribers", type=click.IntRange(min=0), default=1, show_default=True,
                     help="Start once this many nodes subscribe to /joint_states (the graph; 2 "
                          "with a recorder, to record from the first tick)."),
    ]):
        command = option(command)
    return command


@ros_group.command("up")
@click.option("--sim", "with_sim", is_flag=True, help="Also start the azimut_sim bridge (MuJoCo).")
@_configuration_options("ROS parameters YAML (names as in the TOML configuration).")
@_sim_options
@NETWORK_OPTION
@DURATION_OPTION
@user_errors
def up_command(with_sim, params_file, config_path, layout, seed, person, episode_seconds,
               subscribers, allow_network, duration) -> None:
    """Start the five annex-B nodes composed on one executor (and the bridge with --sim)."""
    from .launch import up

    sim_args = ["--layout", str(layout), "--seed", str(seed), "--person", person,
                "--episode", str(episode_seconds), "--subscribers", str(subscribers)]
    up(config_path=config_path, params_file=params_file, with_sim=with_sim, sim_args=sim_args,
       allow_network=allow_network, duration=duration, announce=click.echo)


@ros_group.command("sim")
@_configuration_options("ROS parameters YAML: the simulated robot's geometry and DEAs.")
@_sim_options
@NETWORK_OPTION
@DURATION_OPTION
@user_errors
def sim_command(params_file, config_path, layout, seed, person, episode_seconds, subscribers,
                allow_network, duration) -> None:
    """Run the azimut_sim bridge alone: the MuJoCo platform and a person on the topics."""
    from .launch import sim
    from .sim_bridge import BridgeOptions

    try:
        options = BridgeOptions(layout=layout, seed=seed, person=person,
                                episode_seconds=episode_seconds, subscribers=subscribers)
        options.validate()
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from exc
    sim(config_path=config_path, params_file=params_file, options=options,
        allow_network=allow_network, duration=duration, announce=click.echo)


@ros_group.command("params")
@CONFIG_OPTION
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the YAML here (default: stdout).")
@user_errors
def params_command(config_path, out) -> None:
    """The ROS parameters file of a configuration (the graph's defaults without --config)."""
    from forceguide.experiments.runs import atomic_path

    from .launch import resolve_config
    from .params import params_yaml

    text = params_yaml(resolve_config(config_path, None))
    if out is None:
        click.echo(text, nl=False)
        return
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    click.echo(f"wrote {out}")


@ros_group.command("record")
@click.argument("bag_dir", type=click.Path(file_okay=False))
@click.option("--topic", "topics", multiple=True,
              help="Topic to record (repeatable; default: every topic of the contract).")
@_configuration_options("The graph's ROS parameters file, stored in the bag for the replay.")
@NETWORK_OPTION
@DURATION_OPTION
@user_errors
def record_command(bag_dir, topics, params_file, config_path, allow_network, duration) -> None:
    """Record topics into a rosbag2 (MCAP) that `forceguide replay --bag` and Foxglove open.

    Give it the graph's --config/--params: the bag stores that configuration, and the replay
    uses it."""
    from .launch import resolve_config
    from .record import record

    record(bag_dir, topics or None, config=resolve_config(config_path, params_file),
           allow_network=allow_network, duration=duration, announce=click.echo)


@ros_group.command("watch")
@click.option("--rate", type=float, default=2.0, show_default=True, help="Lines per second.")
@NETWORK_OPTION
@DURATION_OPTION
@user_errors
def watch_command(rate, allow_network, duration) -> None:
    """Print the graph's /cmd_vel, /applied_wrench, /mode and /diagnostics, as another ROS 2
    process sees them (no ROS installation needed beyond forceguide[ros])."""
    from .watch import watch

    watch(rate=rate, allow_network=allow_network, duration=duration, echo=click.echo)
