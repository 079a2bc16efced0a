"""Fixtures for the ROS 2 tests: an isolated ROS graph for each test run.

Every run gets its own ``ROS_DOMAIN_ID`` (from the pid) and discovery limited
to this machine, so tests neither see nor disturb other ROS 2 processes; the
settings go to the test process before ``rclpy.init`` and to every subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from ros_node._env import ensure_ament_prefix

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session", autouse=True)
def ros_isolation() -> Iterator[dict[str, str]]:
    """Set an isolated ROS 2 environment for the session and restore it after."""
    names = (
        "ROS_DOMAIN_ID",
        "ROS_AUTOMATIC_DISCOVERY_RANGE",
        "ROS_STATIC_PEERS",
        "AMENT_PREFIX_PATH",
    )
    saved = {name: os.environ.get(name) for name in names}
    ensure_ament_prefix()
    # 1..100 is valid for every RMW on Linux (ports stay below 65535)
    os.environ["ROS_DOMAIN_ID"] = str(os.getpid() % 100 + 1)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    yield {name: os.environ[name] for name in names if name in os.environ}
    for name, value in saved.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


@pytest.fixture
def subprocess_env(ros_isolation: dict[str, str]) -> dict[str, str]:
    """Environment for a child process: the isolated ROS graph and this checkout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get("PYTHONPATH", "")) if p)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def ros_node(ros_isolation: dict[str, str]) -> Iterator[object]:
    """An rclpy node in a context of its own, shut down after the test."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"cable_sim_test_{os.getpid()}", context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


@pytest.fixture
def spin_until(ros_node: object) -> Iterator[Callable[[Callable[[], bool], float], bool]]:
    """Return ``spin(predicate, timeout_s)``: spin the test node until predicate() or timeout."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_node.context)
    executor.add_node(ros_node)

    def spin(predicate: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                return False
            executor.spin_once(timeout_sec=0.005)
        return True

    yield spin
    executor.shutdown()


def _module_runner(env: dict[str, str], *prefix: str) -> Iterator[Callable[..., subprocess.Popen]]:
    """Yield ``start(*args)`` running ``python -m PREFIX... ARGS``; kill what is left after."""
    started: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        proc = subprocess.Popen(
            [sys.executable, "-m", *prefix, *args],
            env=env,
            cwd=REPO_ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


@pytest.fixture
def run_player(subprocess_env: dict[str, str]) -> Iterator[Callable[..., subprocess.Popen]]:
    """Return ``start(*args)``: start ``python -m ros_node.play ARGS``; killed after the test."""
    yield from _module_runner(subprocess_env, "ros_node.play")


@pytest.fixture
def run_node(subprocess_env: dict[str, str]) -> Iterator[Callable[..., subprocess.Popen]]:
    """Return ``start(*ros_args)``: ``python -m ros_node.node --ros-args ...``; killed after."""
    yield from _module_runner(subprocess_env, "ros_node.node", "--ros-args")
