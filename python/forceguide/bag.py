"""rosbag2 logs of simulator runs (MCAP), and offline replay of a bag through the controller.

Only the pure-Python ``rosbags`` library is used (imported when first needed), never rclpy: this
module imports anywhere, and the live ROS nodes reuse its plain functions
(:func:`diagnostic_summary`, :func:`push_path_points`, :func:`costmap_data`).

Writing (:func:`write_sim_bag`, ``forceguide sim push-test|path|corridor --bag DIR``): a rosbag2
folder (``metadata.yaml``, version 9, + one zstd-chunked ``.mcap`` file) with the ROS 2 Kilted
message definitions of rosbags' typestore. Every header stamp is the simulation time
t = tick x dt as exact integer nanoseconds (from 0), and every message's bag timestamp equals
its stamp (messages without a header: the tick's stamp). Topics (docs/bags.md has the table):

=====================  ==================================  ========  =====================
topic                  type                                rate      frame
=====================  ==================================  ========  =====================
/joint_states          sensor_msgs/msg/JointState          tick      base_link
/scan                  sensor_msgs/msg/LaserScan           laser     laser
/local_costmap         nav_msgs/msg/OccupancyGrid          laser     base_link (at the scan)
/cmd_vel               geometry_msgs/msg/Twist             tick      (base_link)
/user_cmd_vel          geometry_msgs/msg/Twist             tick      (base_link)
/applied_wrench        geometry_msgs/msg/WrenchStamped     tick      base_link
/ground_truth_wrench   geometry_msgs/msg/WrenchStamped     tick      base_link
/mode                  std_msgs/msg/UInt8                  tick      -
/wheel_commands        sensor_msgs/msg/JointState          tick      base_link
/push_goal             geometry_msgs/msg/PoseStamped       50 Hz     base_link
/push_path             nav_msgs/msg/Path                   50 Hz     base_link
/odom                  nav_msgs/msg/Odometry               100 Hz    odom -> base_link
/ground_truth_odom     nav_msgs/msg/Odometry               100 Hz    odom -> base_link
/tf                    tf2_msgs/msg/TFMessage              100 Hz    odom -> base_link
/tf_static             tf2_msgs/msg/TFMessage              once      base_link -> laser
/diagnostics           diagnostic_msgs/msg/DiagnosticArray 10 Hz     -
=====================  ==================================  ========  =====================

(tick = the control rate, 1 kHz by default; laser = 10 Hz by default.) JointState names are
``steer_0..3`` (position = steering angle [rad], effort = steering torque as sensed [N m]) and
``wheel_0..3`` (velocity = wheel angular speed [rad/s]) in the wheel order 0 front-left,
1 rear-left, 2 rear-right, 3 front-right; a value that is not measured (a steering rate, a
wheel's angle or torque) is NaN, not a made-up 0. /wheel_commands has the set points the same
way (steer_i position, wheel_i velocity) and no effort. /local_costmap is the controller's
own occupancy grid right after the scan (0 free, 100 occupied, -1 unknown), only when it ran
shared control. /ground_truth_wrench (the wrench applied to the simulated platform, reduced to
P) is logged at every tick like the estimate /applied_wrench, so that the estimator's delay
(a few ms) can be measured from the bag. /odom and /tf carry the controller's odometry (the
pose it integrates from the wheels, and the measured twist), as the live graph publishes it;
/ground_truth_odom the simulator's true pose and twist. The run's configuration (the whole
TOML, with ``shared_control.enabled`` as the controller really ran), the scenario, its options
and the seed go in the metadata's ``custom_data`` (keys ``forceguide.*``), so that a replay can
reproduce the run.

Replay (:func:`replay_bag`, ``forceguide replay --bag DIR --out OUT.csv``): /joint_states
(joints found by name, in any order) and /scan (if present) from any rosbag2 (MCAP or sqlite3,
from the simulator or a real robot), in header-stamp order, a scan before a joint state of the
same stamp (as in the simulator, where the scan reaches the controller before the tick's
step); dt of message k is (stamp[k] - stamp[k-1]) / 1e9 from the integer nanoseconds (message 0,
and the first after a silence, take the nominal 1 / estimator.sample_rate_hz), so a 1 ms tick
replays with exactly the simulator's dt = 1e-3 -- the live graph's rule, one implementation:
:class:`forceguide.EventDriver`. The output is
the CSV replay's (:data:`forceguide.replay.OUTPUT_COLUMNS`, written atomically), with t [s]
counted from the first /joint_states stamp. A simulator bag replays to the same bits: the
laser's ranges and angles are float32 in the simulator too (``forceguide.sim.lidar``).
"""
from __future__ import annotations

# The public face of forceguide.logs: the writer, the reader and the replay live there, one
# module each; the topic contract is forceguide.contract's.
from forceguide.contract import (DIAGNOSTIC_ERROR, DIAGNOSTIC_OK, DIAGNOSTIC_WARN, JOINT_NAMES,
                                 STEER_JOINTS, WHEEL_JOINTS, diagnostic_summary)
from forceguide.logs.bag_common import (CUSTOM_PREFIX, DIAGNOSTICS_RATE_HZ, FORMAT_VERSION, GOAL_RATE_HZ,
                                        LIVE_TOPICS, ODOM_RATE_HZ, TOPICS, BagError, check_bag_target,
                                        config_toml, costmap_data, push_path_points)
from forceguide.logs.bag_read import BagRecording, read_bag
from forceguide.logs.bag_replay import BagReplay, bag_config, replay_bag, run_bag
from forceguide.logs.bag_write import write_sim_bag

__all__ = [
    "TOPICS", "LIVE_TOPICS", "JOINT_NAMES", "STEER_JOINTS", "WHEEL_JOINTS", "CUSTOM_PREFIX", "BagError",
    "BagRecording", "BagReplay", "DIAGNOSTIC_OK", "DIAGNOSTIC_WARN", "DIAGNOSTIC_ERROR",
    "DIAGNOSTICS_RATE_HZ", "FORMAT_VERSION", "GOAL_RATE_HZ", "ODOM_RATE_HZ",
    "check_bag_target", "config_toml", "costmap_data", "diagnostic_summary", "push_path_points",
    "read_bag", "replay_bag", "run_bag", "bag_config", "write_sim_bag",
]
