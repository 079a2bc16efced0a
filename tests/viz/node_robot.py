"""The robot markers of viz/from_bag.py's contract, as the node is to publish them.

A reference for the node: :func:`robot_markers` builds the ``robot`` namespace's markers of
one output tick from the scene's robot at the tick's joint sample; :func:`add_robot_markers`
copies a bag the node recorded, adding them to each ``cable/markers`` MarkerArray (at the
joint sample whose stamp the MarkerArray carries), so today's recordings can be checked
against the contract. Test-side only: it needs cable_sim and ROS messages.

Per shape (``Marker`` fields): ``ns = "robot"``, ``id`` stable per shape, ``text`` the link
name, ``header`` the MarkerArray's (``frame_id`` ``world``, stamp of the joint sample),
``action = ADD``, ``pose`` the shape's world pose (link pose times the visual origin),
``color`` the URDF colour (or grey). Kinds: URDF mesh -> ``MESH_RESOURCE`` with
``mesh_resource = file://<resolved absolute path>`` and ``scale`` the mesh scale; box ->
``CUBE`` (``scale`` the edge lengths); cylinder -> ``CYLINDER`` (``scale = (2r, 2r,
length)``); sphere -> ``SPHERE`` (``scale = 2r`` each); a link without a visual ->
``LINE_LIST`` from the link origin to its skeleton end in the link frame (``pose`` the link
pose, ``scale.x`` 0, so the viewer picks the width).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cable_sim.runs.build import make_robot
from cable_sim.scene import load_scene
from cable_sim.mechanics.visuals import read_visuals


def _pose_msg(T: np.ndarray):
    from geometry_msgs.msg import Pose

    from viz.geometry import rotation_quaternions

    x, y, z, w = rotation_quaternions(T[:3, :3])
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in T[:3, 3])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = float(x), float(y), float(z), float(w)
    return pose


def scene_shapes(scene: dict):
    """The robot and its shapes: ``(robot, [(link, kind, origin (4, 4), size (3,), mesh, rgba)])``."""
    robot = make_robot(scene)
    shapes = []
    if scene.robot.urdf:
        for v in read_visuals(scene.robot.urdf).visuals:
            shapes.append((v.link, v.kind, v.origin, v.size, v.mesh, v.color))
    drawn = {s[0] for s in shapes}
    for name in robot.order:
        ln = robot.links[name]
        end = ln.length_hint if ln.length_hint is not None else None
        if name not in drawn and end is not None and np.any(end):
            shapes.append((name, "segment", np.eye(4), np.asarray(end, float), "", np.full(4, np.nan)))
    return robot, shapes


def robot_markers(header, robot, shapes, joints: dict[str, float]) -> list:
    """The ``robot`` markers of one tick at joint positions ``joints``."""
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker

    states = robot.forward(joints)
    types = {"mesh": Marker.MESH_RESOURCE, "box": Marker.CUBE, "cylinder": Marker.CYLINDER,
             "sphere": Marker.SPHERE, "segment": Marker.LINE_LIST}
    out = []
    for i, (link, kind, origin, size, mesh, rgba) in enumerate(shapes):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = states[link].R, states[link].p
        m = Marker(ns="robot", id=i, type=types[kind], action=Marker.ADD, text=link)
        m.header = header
        m.pose = _pose_msg(T @ origin)
        color = rgba if np.all(np.isfinite(rgba)) else (0.67, 0.7, 0.75, 1.0)
        m.color = ColorRGBA(r=float(color[0]), g=float(color[1]), b=float(color[2]), a=float(color[3]))
        if kind == "mesh":
            m.mesh_resource = f"file://{mesh}" if mesh.startswith("/") else mesh
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in size)
        elif kind == "box":
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in size)
        elif kind == "cylinder":
            m.scale.x = m.scale.y = 2 * float(size[0])
            m.scale.z = float(size[1])
        elif kind == "sphere":
            m.scale.x = m.scale.y = m.scale.z = 2 * float(size[0])
        else:
            m.points = [Point(), Point(x=float(size[0]), y=float(size[1]), z=float(size[2]))]
        out.append(m)
    return out


def add_robot_markers(bag_in: Path, bag_out: Path, scene_path: Path) -> int:
    """Copy a node's bag, adding the robot markers to every ``cable/markers``; returns the ticks changed."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    from ros_node.bag import BagWriter, list_topics, read_raw_messages

    robot, shapes = scene_shapes(load_scene(scene_path))
    joints: dict[int, dict[str, float]] = {}
    for topic, _, _, data in read_raw_messages(bag_in):
        if topic.endswith("joint_states"):
            msg = deserialize_message(data, JointState)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            joints[stamp] = dict(zip(msg.name, msg.position, strict=False))
    changed = 0
    with BagWriter(bag_out) as bag:
        for name, info in list_topics(bag_in).items():
            bag.add_topic(name, info.type_name)
        for topic, _, log_time, data in read_raw_messages(bag_in):
            if topic.endswith("cable/markers"):
                msg = deserialize_message(data, MarkerArray)
                header = msg.markers[0].header
                stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
                if stamp in joints:
                    msg.markers = list(msg.markers) + robot_markers(header, robot, shapes, joints[stamp])
                    changed += 1
                bag.write(topic, msg, log_time)
            else:
                bag.write(topic, data, log_time)
    return changed
