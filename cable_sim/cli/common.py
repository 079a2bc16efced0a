"""What the commands share: scene arguments, reading bags (through ``ros_node``), outputs."""

from pathlib import Path

from cable_sim.io.errors import InputError
from cable_sim.io.jsonio import dumps
from cable_sim.io.tables import write_history
from cable_sim.scene import load_scene


def add_scene_args(p):
    """The arguments every scene command takes."""
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key, value parsed as TOML (repeatable; file names "
                   "are relative to the current folder)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", type=Path, help="write summary.json, history.csv and frames.npz "
                   "to this folder")
    p.add_argument("--trajectory", type=Path, metavar="BAG",
                   help="take the robot trajectory from a bag (rosbag2 folder or .mcap)")
    p.add_argument("--topic", default="joint_trajectory",
                   help="topic of the trajectory in --trajectory (JointTrajectory or "
                   "JointState; default %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def bag_samples(path, topic):
    """Joint samples (t, names, positions, velocities) of a bag's topic (the ROS node's
    bag reader; an unreadable bag is an error naming it)."""
    from ros_node.bag import read_joint_samples
    try:
        s = read_joint_samples(path, topic)
    except FileNotFoundError:
        raise InputError(f"{path}: no such bag") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: {exc}") from None
    return s.t, list(s.names), s.positions, s.velocities


def scene_and_samples(args):
    """The scene of a command's arguments and the trajectory samples it runs on (a bag
    given with --trajectory, or the scene's own ``trajectory.bag``), or None."""
    scene = load_scene(args.scene, args.overrides)
    if args.trajectory is not None:
        return scene, bag_samples(args.trajectory, args.topic)
    if scene.trajectory.bag:
        return scene, bag_samples(scene.trajectory.bag, scene.trajectory.topic)
    return scene, None


def write_outputs(out, summary, columns, frames=None):
    """``summary.json``, ``history.csv`` (and ``frames.npz``) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(dumps(summary, indent=2) + "\n")
    write_history(out / "history.csv", columns)
    if frames is not None:
        frames.save(out / "frames.npz", critical_point=summary.get("critical_point"))
