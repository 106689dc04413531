"""Start the graph (``forceguide ros up``) or the simulator bridge (``forceguide ros sim``).

Both set the DDS discovery range to loopback first (unless ``allow_network``), print what they
started, and stop cleanly on Ctrl-C or SIGTERM: nodes destroyed, the context shut down, a child
bridge process terminated and waited for.
"""
from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path
from typing import Callable, Sequence

from forceguide.config import Config, load_config

from . import discovery_range, init, stop_on_signals
from .params import params_yaml, read_params_file, ros_defaults

__all__ = ["resolve_config", "up", "sim"]


def resolve_config(config_path: str | Path | None, params_file: str | Path | None) -> Config:
    """The graph's configuration: its defaults (:func:`ros_defaults`: shared control on), the
    keys a TOML file sets over them, a ROS parameters file over that -- validated before
    anything starts (ConfigError naming the file and the key)."""
    from forceguide.config import config_from_mapping, tomllib

    values = ros_defaults()
    if config_path:
        load_config(config_path)  # its own errors, named after it
        with open(config_path, "rb") as handle:
            for section, table in tomllib.load(handle).items():
                values.setdefault(section, {}).update(table)
    if params_file is not None:
        return read_params_file(params_file, values)
    return config_from_mapping(values, str(config_path) if config_path else None)


def _ros_args(config: Config, params_file: str | Path | None, workdir: Path) -> list[str]:
    """rclpy's arguments: the parameters file as given (so `ros2 param` tooling sees ROS's own
    semantics), or one written from the configuration."""
    if params_file is None:
        params_file = workdir / "forceguide_params.yaml"
        params_file.write_text(params_yaml(config), encoding="utf-8")
    return ["--ros-args", "--params-file", str(params_file)]


def _spin(context, nodes, stop: threading.Event, duration: float | None = None) -> None:
    """Spin ``nodes`` on one executor until ``stop`` is set (or ``duration`` has passed).

    One blocking spin that a future ends: polling ``spin_once`` with a timeout instead left the
    executor, now and then, waiting out that timeout with messages ready (50 ms stalls)."""
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.task import Future

    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    done = Future(executor=executor)

    def finish_on_stop() -> None:
        stop.wait(duration)
        done.set_result(True)  # wakes the executor
        executor.wake()

    threading.Thread(target=finish_on_stop, daemon=True).start()
    try:
        executor.spin_until_future_complete(done)
    except ExternalShutdownException:
        pass
    finally:
        stop.set()
        executor.shutdown(timeout_sec=1.0)


def up(*, config_path=None, params_file=None, with_sim: bool = False, sim_args: Sequence[str] = (),
       allow_network: bool = False, duration: float | None = None,
       announce: Callable[[str], None] = print) -> None:
    """Run the five annex-B nodes composed on one executor; ``with_sim`` also starts the
    ``azimut_sim`` bridge as a child process."""
    import tempfile

    from .nodes import NODE_NAMES, ForceGuidanceGraph

    config = resolve_config(config_path, params_file)
    scope = discovery_range(allow_network)
    child = None
    with tempfile.TemporaryDirectory(prefix="forceguide-ros-") as workdir:
        context = init(_ros_args(config, params_file, Path(workdir)), allow_network=allow_network)
        stop = threading.Event()
        restore_signals = stop_on_signals(stop.set)
        graph = ForceGuidanceGraph(context, config)
        try:
            if with_sim:
                cmd = [sys.executable, "-m", "forceguide", "ros", "sim", *sim_args]
                if config_path:
                    cmd += ["--config", str(config_path)]
                if params_file:  # the same robot: geometry and DEA from the same parameters
                    cmd += ["--params", str(params_file)]
                if allow_network:
                    cmd.append("--network")
                child = subprocess.Popen(cmd)
            announce(f"forceguide ros up: nodes {', '.join(NODE_NAMES)} composed on one executor "
                     f"(DDS discovery {scope}); shared control "
                     f"{'on' if graph.shared_enabled else 'off'}")
            announce("  in  /joint_states /scan   out  /cmd_vel /user_cmd_vel /applied_wrench "
                     "/mode /wheel_commands /push_goal /push_path /local_costmap /diagnostics")
            if child is not None:
                announce(f"  azimut_sim bridge: process {child.pid}")
            announce("Ctrl-C or SIGTERM stops.")
            if child is not None:  # a bridge that dies ends the run
                threading.Thread(target=lambda: (child.wait(), stop.set()), daemon=True).start()
            _spin(context, graph.nodes, stop, duration)
        finally:
            if child is not None and child.poll() is None:
                child.terminate()
                try:
                    child.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    child.kill()
                    child.wait()
            graph.destroy()
            context.try_shutdown()
            restore_signals()
            announce("forceguide ros up: stopped")


def sim(*, config_path=None, params_file=None, options=None, allow_network: bool = False,
        duration: float | None = None, max_episodes: int | None = None,
        announce: Callable[[str], None] = print) -> None:
    """Run the ``azimut_sim`` bridge: the real-time loop in this thread, messages in another."""
    from .sim_bridge import BridgeOptions, SimBridge

    config = resolve_config(config_path, params_file)
    options = options or BridgeOptions()
    options.validate()
    scope = discovery_range(allow_network)
    context = init([], allow_network=allow_network)
    bridge = SimBridge(context, config, options)
    restore_signals = stop_on_signals(bridge.stop)
    spinner = threading.Thread(target=_spin, args=(context, [bridge.node], bridge.stopping),
                               daemon=True)
    spinner.start()
    announce(f"forceguide ros sim: azimut_sim, corridor layout {options.layout}, seed "
             f"{options.seed}, person {options.person} (DDS discovery {scope})")
    announce("  out  /joint_states /scan /ground_truth_wrench /ground_truth_odom   in  /wheel_commands")
    timer = None
    if duration is not None:
        timer = threading.Timer(duration, bridge.stop)
        timer.start()
    try:
        bridge.run(max_episodes)
    finally:
        bridge.stop()
        if timer is not None:
            timer.cancel()
        spinner.join(timeout=2.0)
        bridge.destroy()
        context.try_shutdown()
        restore_signals()  # the handlers hold the bridge: let it go before the interpreter ends
        announce(f"forceguide ros sim: stopped after {bridge.episodes} episode(s)")

