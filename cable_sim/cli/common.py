"""What the commands share: scene arguments, reading bags (through ``ros_node``), outputs."""

from pathlib import Path

from cable_sim.io.errors import InputError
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


def add_life_args(p):
    """The arguments of ``cable-sim life``: a scene command's, and a Rerun recording."""
    add_scene_args(p)
    p.add_argument("--rerun", metavar="RRD", help="also write a Rerun recording")


def bag_samples(path, topic):
    """Joint samples (t, names, positions, velocities, source) of a bag's topic (the ROS
    node's bag reader).  Whatever the reader raises on a missing, damaged or truncated bag
    is one error naming the bag (exit 2); its warnings (a bag not closed) join the message,
    or become one line on stderr when the bag could still be read."""
    import sys
    import warnings
    from ros_node.bag import read_joint_samples
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.simplefilter("ignore", DeprecationWarning)   # a library's, not the bag's
        try:
            s = read_joint_samples(path, topic)
        except FileNotFoundError:
            raise InputError(f"{path}: no such bag") from None
        except KeyboardInterrupt:
            raise
        except Exception as exc:  # noqa: BLE001 - a damaged file can fail in any library
            why = " ".join(str(w.message) for w in caught)
            damaged = f"the bag is truncated or damaged ({why}); " if why else ""
            detail = " ".join(str(exc).replace(f"{path}: ", "").split()) or "no detail"
            raise InputError(f"{path}: {damaged}cannot read topic {topic!r}: "
                             f"{type(exc).__name__ + ': ' if not isinstance(exc, (OSError, ValueError)) else ''}"
                             f"{detail}") from None
    for w in caught:
        print(f"cable-sim: warning: {path}: {w.message}", file=sys.stderr)
    return s.t, list(s.names), s.positions, s.velocities, f"{path} {topic}"


def scene_and_samples(args):
    """The scene of a command's arguments and the trajectory samples it runs on (a bag
    given with --trajectory, or the scene's own ``trajectory.bag``), or None."""
    scene = load_scene(args.scene, args.overrides)
    if args.trajectory is not None:
        return scene, bag_samples(args.trajectory, args.topic)
    if scene.trajectory.bag:
        return scene, bag_samples(scene.trajectory.bag, scene.trajectory.topic)
    return scene, None
