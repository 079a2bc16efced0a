"""``cable-sim-play``: publish the joint motion recorded in a bag, with its timing.

The player publishes the original serialized messages of the chosen topics
(by default every ``sensor_msgs/msg/JointState`` and
``trajectory_msgs/msg/JointTrajectory`` topic of the bag) with the QoS their
publishers offered when recorded, spaced as their log times were, scaled by
``1/rate``. Topic names are used as relative names, so ``--ros-args -r
__ns:=/robot`` or ``-r joint_states:=/other`` remap them.

Examples
--------
Play a recording twice as fast, once a node listens::

    cable-sim-play run1 --rate 2 --wait-for-subscribers 1
"""

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import argparse  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Mapping, Sequence  # noqa: E402
from typing import Any  # noqa: E402

import rclpy  # noqa: E402
from mcap.exceptions import McapError  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import (  # noqa: E402
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSLivelinessPolicy,
    QoSProfile,
    QoSReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rclpy.utilities import remove_ros_args  # noqa: E402

from ros_node.bag import (  # noqa: E402
    JOINT_STATE_TYPE,
    JOINT_TRAJECTORY_TYPE,
    TopicInfo,
    list_topics,
    message_class,
    read_raw_messages,
)

PROG = "cable-sim-play"
PLAYABLE_TYPES = (JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE)
#: Longest wait at the end for reliable subscribers to acknowledge the last
#: messages. Fast DDS sometimes acknowledges only at its next heartbeat
#: (about 3 s) although the data arrived at once, so the wait is kept short.
ACK_TIMEOUT_S = 1.0
#: Pause after the subscribers have matched: the publisher learns of a
#: subscription slightly before the subscription learns of the publisher, and
#: a best-effort message sent in between may be dropped.
MATCH_SETTLE_S = 0.25
_INT64_MAX = 2**63 - 1


class PlayError(Exception):
    """A problem with the user's input, reported in one line (exit status 2)."""


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _non_negative_float(text: str) -> float:
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """Build the command-line parser of ``cable-sim-play``.

    Returns
    -------
    argparse.ArgumentParser
        The parser; ROS arguments (``--ros-args ...``) are removed before it runs.
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Publish the joint states / joint trajectories recorded in a bag "
        "with their original timing. ROS arguments may follow --ros-args.",
    )
    parser.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    parser.add_argument(
        "--rate",
        type=_positive_float,
        default=1.0,
        metavar="R",
        help="playback speed factor: 2 plays twice as fast (default: 1)",
    )
    parser.add_argument(
        "--loop", action="store_true", help="start again from the beginning after the end"
    )
    parser.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="topics to publish (default: every JointState and JointTrajectory topic)",
    )
    parser.add_argument(
        "--start-delay",
        type=_non_negative_float,
        default=0.0,
        metavar="S",
        help="seconds to wait before the first message (default: 0)",
    )
    parser.add_argument(
        "--wait-for-subscribers",
        type=_non_negative_int,
        default=0,
        metavar="N",
        help="before starting, wait until every topic has N subscribers "
        "(at most --wait-timeout seconds; default: 0, do not wait)",
    )
    parser.add_argument(
        "--wait-timeout",
        type=_non_negative_float,
        default=10.0,
        metavar="S",
        help="longest wait for --wait-for-subscribers, in seconds (default: 10)",
    )
    return parser


def select_topics(
    topics: Mapping[str, TopicInfo], requested: Sequence[str] | None, bag: str
) -> list[TopicInfo]:
    """Choose the topics to play.

    Parameters
    ----------
    topics : Mapping of str to TopicInfo
        Topics of the bag (see :func:`ros_node.bag.list_topics`).
    requested : sequence of str or None
        Topic names asked for (a leading ``/`` may be omitted); None selects
        every JointState and JointTrajectory topic with messages.
    bag : str
        Bag path, for messages.

    Returns
    -------
    list of TopicInfo
        The topics, in the bag's order.

    Raises
    ------
    PlayError
        If a requested topic is missing or nothing is playable.
    """
    present = ", ".join(f"{t.name} ({t.type_name})" for t in topics.values()) or "none"
    if requested is None:
        chosen = [
            t for t in topics.values() if t.type_name in PLAYABLE_TYPES and t.message_count > 0
        ]
        if not chosen:
            raise PlayError(
                f"no playable topics (JointState or JointTrajectory messages) in {bag}; "
                f"topics present: {present}"
            )
        return chosen
    chosen = []
    for name in requested:
        info = topics.get(name) or topics.get("/" + name.lstrip("/"))
        if info is None:
            raise PlayError(f"topic {name!r} is not in {bag}; topics present: {present}")
        if info not in chosen:
            chosen.append(info)
    return chosen


def qos_profile_for(info: TopicInfo) -> Any:
    """The QoS profile to publish a recorded topic with.

    The first offered profile recorded for the topic is used, as rosbag2's
    player does; policies recorded as ``unknown`` (rosbag2 records what the
    middleware reports) fall back to keep-last 10 / volatile / the default
    reliability of the type: reliable for trajectories, best effort (sensor
    data) for joint states.

    Parameters
    ----------
    info : TopicInfo
        The recorded topic.

    Returns
    -------
    rclpy.qos.QoSProfile
        The profile.
    """
    base = qos_profile_sensor_data if info.type_name == JOINT_STATE_TYPE else QoSProfile(depth=10)
    if not info.offered_qos_profiles:
        return base
    recorded = info.offered_qos_profiles[0]

    def policy(enum: Any, key: str, fallback: Any) -> Any:
        value = recorded.get(key)
        try:
            # metadata v9 stores names ("best_effort"), older versions integers
            member = enum[value.upper()] if isinstance(value, str) else enum(value)
        except (KeyError, ValueError, TypeError):
            return fallback
        return fallback if member.name in ("UNKNOWN", "SYSTEM_DEFAULT") else member

    def duration(key: str) -> Duration:
        value = recorded.get(key) or {}
        ns = int(value.get("sec", 0)) * 1_000_000_000 + int(value.get("nsec", 0))
        return Duration(nanoseconds=min(max(ns, 0), _INT64_MAX))

    history = policy(QoSHistoryPolicy, "history", QoSHistoryPolicy.KEEP_LAST)
    depth = int(recorded.get("depth") or 0) or 10
    return QoSProfile(
        history=history,
        depth=depth,
        reliability=policy(QoSReliabilityPolicy, "reliability", base.reliability),
        durability=policy(QoSDurabilityPolicy, "durability", QoSDurabilityPolicy.VOLATILE),
        deadline=duration("deadline"),
        lifespan=duration("lifespan"),
        liveliness=policy(QoSLivelinessPolicy, "liveliness", QoSLivelinessPolicy.SYSTEM_DEFAULT),
        liveliness_lease_duration=duration("liveliness_lease_duration"),
        avoid_ros_namespace_conventions=bool(recorded.get("avoid_ros_namespace_conventions")),
    )


class BagPlayer(Node):
    """Node that owns one publisher for each played topic.

    Parameters
    ----------
    topics : list of TopicInfo
        The recorded topics to publish.

    Attributes
    ----------
    publishers_by_topic : dict of str to rclpy.publisher.Publisher
        Keyed by the recorded topic name.
    """

    def __init__(self, topics: list[TopicInfo]) -> None:
        super().__init__("cable_sim_play")
        self.publishers_by_topic = {}
        for info in topics:
            # relative name, so that --ros-args namespaces and remaps apply to it
            self.publishers_by_topic[info.name] = self.create_publisher(
                message_class(info.type_name), info.name.lstrip("/"), qos_profile_for(info)
            )


def _wait_for_subscribers(node: Any, count: int, timeout_s: float) -> bool:
    """Wait until every publisher has ``count`` matched subscriptions."""
    deadline = time.monotonic() + timeout_s
    publishers = list(node.publishers_by_topic.values())
    while True:
        if all(p.get_subscription_count() >= count for p in publishers):
            time.sleep(MATCH_SETTLE_S)
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.02)


def _sleep_until(target: float) -> None:
    while (remaining := target - time.monotonic()) > 0:
        time.sleep(remaining)


def play(node: Any, bag: str, topics: list[str], rate: float, loop: bool) -> int:
    """Publish the recorded messages with their log-time spacing divided by ``rate``.

    When looping, each pass starts one mean message interval after the last
    message of the previous pass (1 s of log time for a single message), so a
    loop keeps the recorded rhythm and a one-message bag does not flood.

    Parameters
    ----------
    node : BagPlayer
        The player node.
    bag : str
        Bag directory or ``.mcap`` file.
    topics : list of str
        Recorded topic names to publish.
    rate : float
        Speed factor (> 0).
    loop : bool
        Repeat until interrupted.

    Returns
    -------
    int
        Number of messages published.
    """
    published = 0
    publishers = node.publishers_by_topic
    start_wall = time.monotonic()
    while True:
        first_log = last_log = None
        count = 0
        for topic, _type, log_time, data in read_raw_messages(bag, topics):
            if first_log is None:
                first_log = log_time
            last_log = log_time
            _sleep_until(start_wall + (log_time - first_log) / 1e9 / rate)
            # bytes go out unchanged: no deserialize / re-serialize round trip
            publishers[topic].publish(data)
            count += 1
        published += count
        if not loop or first_log is None:
            return published
        span = (last_log - first_log) / 1e9
        period = span + (span / (count - 1) if count > 1 and span > 0 else 1.0)
        start_wall += period / rate


def _wait_for_acks(node: Any) -> None:
    """Give subscribers the chance to receive the last messages before exiting."""
    # Publication is asynchronous in rmw_fastrtps: linger a little even for
    # best-effort topics, whose wait_for_all_acked returns at once.
    time.sleep(0.1)
    deadline = time.monotonic() + ACK_TIMEOUT_S
    for publisher in node.publishers_by_topic.values():
        remaining = deadline - time.monotonic()
        if remaining > 0.001:  # a zero timeout could mean "no limit" to an rmw
            publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cable-sim-play``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when None. ROS
        arguments after ``--ros-args`` go to rclpy.

    Returns
    -------
    int
        0 when the bag was played (or playback was interrupted with Ctrl-C or
        SIGTERM), 2 on bad input.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        own_args = remove_ros_args([PROG, *argv])[1:]
    except RuntimeError as exc:  # rclpy's errors for malformed --ros-args
        print(f"{PROG}: error: bad ROS arguments: {exc}", file=sys.stderr)
        return 2
    args = build_parser().parse_args(own_args)
    try:
        chosen = select_topics(list_topics(args.bag), args.topics, args.bag)
        for info in chosen:
            message_class(info.type_name)
    except (PlayError, OSError, ValueError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0
    except Exception as exc:  # a damaged file: report it, no traceback
        print(f"{PROG}: error: cannot read {args.bag}: {exc}", file=sys.stderr)
        return 2

    # rclpy's own handlers would only shut the context down; we want Ctrl-C
    # and SIGTERM to unwind playback so publishers are destroyed cleanly.  SIGINT too,
    # explicitly: a player started in the background by a shell without job control
    # inherits SIGINT ignored, and Python then installs no handler (kill -INT did nothing)
    previous_term = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    previous_int = signal.signal(signal.SIGINT, _raise_keyboard_interrupt)
    node = None
    try:
        try:
            rclpy.init(args=[PROG, *argv], signal_handler_options=SignalHandlerOptions.NO)
            node = BagPlayer(chosen)
        except (RuntimeError, ValueError, TypeError) as exc:  # e.g. bad --ros-args
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return 2
        log = node.get_logger()
        if args.wait_for_subscribers and not _wait_for_subscribers(
            node, args.wait_for_subscribers, args.wait_timeout
        ):
            log.warning(
                f"not every topic has {args.wait_for_subscribers} subscriber(s) after "
                f"{args.wait_timeout:g} s; playing anyway"
            )
        time.sleep(args.start_delay)
        names = [info.name for info in chosen]
        log.info(f"playing {', '.join(names)} from {args.bag} at rate {args.rate:g}")
        count = play(node, args.bag, names, args.rate, args.loop)
        _wait_for_acks(node)
        log.info(f"published {count} messages")
    except KeyboardInterrupt:
        pass
    except (McapError, OSError, ValueError) as exc:  # the bag is damaged further on
        print(f"{PROG}: error: cannot read {args.bag}: {exc}", file=sys.stderr)
        return 2
    finally:
        # a second Ctrl-C must not interrupt the clean-up with a traceback
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        signal.signal(signal.SIGTERM, previous_term)
        signal.signal(signal.SIGINT, previous_int)
    return 0


if __name__ == "__main__":
    sys.exit(main())
