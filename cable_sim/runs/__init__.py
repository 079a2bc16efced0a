"""Runs of a scene: building the simulation, one run with its observers and error estimate,
a job (the outputs a command needs), the live face without ROS, studies and calibration."""
