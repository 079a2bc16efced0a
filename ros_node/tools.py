"""``cable-sim-bag-from-csv``: a joint trajectory CSV as a bag that ``cable-sim-play`` plays.

The CSV is the one ``cable-sim`` reads (``cable_sim.io.tables.read_trajectory_csv``): a header
``t,<joint names...>`` then one row per sample, time in s, positions in rad (m for
prismatic joints).

Examples
--------
::

    cable-sim-bag-from-csv motion.csv run0 --kind joint_states
    cable-sim-play run0
"""

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import argparse  # noqa: E402
import sys  # noqa: E402

from cable_sim.io.errors import InputError  # noqa: E402
from cable_sim.io.tables import read_trajectory_csv  # noqa: E402
from ros_node.bag import write_trajectory_bag  # noqa: E402

PROG = "cable-sim-bag-from-csv"


def build_parser():
    """The command-line parser of ``cable-sim-bag-from-csv``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description="Write a joint trajectory CSV (t,<joints...>) as a rosbag2 "
        "MCAP bag for cable-sim-play and cable-sim-node.")
    parser.add_argument("csv", metavar="CSV", help="trajectory file, header t,<joint names>")
    parser.add_argument("out", metavar="OUT", help="bag directory to create")
    parser.add_argument(
        "--kind", choices=("joint_states", "joint_trajectory"), default="joint_states",
        help="joint_states: one sensor_msgs/JointState per row, stamped with its t (the "
        "default; what the node simulates live); joint_trajectory: one "
        "trajectory_msgs/JointTrajectory (the node's look-ahead)")
    parser.add_argument("--topic", help="topic name (default /joint_states or "
                        "/joint_trajectory)")
    parser.add_argument("--t0", type=float, default=None, metavar="S",
                        help="joint_states: stamp of the first sample, s (default: the CSV's "
                        "t, or 1 s if that is 0: a zero header stamp means 'unset' in ROS)")
    return parser


def main(argv=None):
    """Run ``cable-sim-bag-from-csv``; returns 0, or 2 on bad input (one line on stderr)."""
    args = build_parser().parse_args(argv)
    try:
        t, names, positions = read_trajectory_csv(args.csv)
        if args.kind == "joint_states":
            t0 = args.t0 if args.t0 is not None else (t[0] if t[0] > 0 else 1.0)
            t = t - t[0] + t0
        write_trajectory_bag(args.out, t, names, positions, kind=args.kind, topic=args.topic)
    except (InputError, ValueError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.out}: {len(t)} samples of {', '.join(names)} "
          f"({t[-1] - t[0]:g} s) as {args.kind}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
