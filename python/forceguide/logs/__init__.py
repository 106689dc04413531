"""Logs of runs: rosbag2 bags of the simulator's runs (write), bags from anywhere (read) and
their replay through the controller. :mod:`forceguide.bag` is their public face; the CSV
recordings and their replay are :mod:`forceguide.replay`'s."""
