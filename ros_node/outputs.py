"""The node's drawn and plotted outputs: markers and point clouds, stamped and framed.

Every message here carries the header of the joint sample whose state it shows (the stamp
copied as integers, never rebuilt from a float) and the node's ``frame_id``.

``cable/markers`` (``visualization_msgs/MarkerArray``), by namespace:

* ``robot``: one ``LINE_LIST`` per link (id = the link's index in the robot's order), from
  the link frame to the end of its drawn segment (``draw_to``; links that draw nothing are
  left out);
* ``cable``: a ``LINE_STRIP`` (id 0) through the centre line, ``scale.x`` the cable's
  thickness (``cable.height``), each point coloured by the axial strain on the top surface;
* ``points``: a ``SPHERE_LIST`` (id 0) at the points of interest, coloured by their strain;
* ``critical``: a ``TEXT_VIEW_FACING`` (id 0) above the critical point with its name.

``cable/cloud`` and ``cable/points`` (``sensor_msgs/PointCloud2``): the centre line with
fields ``x y z strain stress`` (float32), the points of interest with ``x y z strain stress``
(float32) and ``damage damage_rate`` (float64), in the order of ``cable/point_names``.
"""

import numpy as np
from geometry_msgs.msg import Point
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ros_node.messages import strain_colors

__all__ = ["cloud", "header", "scene_markers"]

_WHITE = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
_GREY = ColorRGBA(r=0.7, g=0.7, b=0.75, a=1.0)
_MAGENTA = ColorRGBA(r=1.0, g=0.0, b=1.0, a=1.0)
_TYPES = {np.float32: (PointField.FLOAT32, 4), np.float64: (PointField.FLOAT64, 8)}


def header(sec, nanosec, frame_id):
    """A ``std_msgs/Header`` with the stamp ``sec, nanosec`` (integers, as received)."""
    h = Header(frame_id=frame_id)
    h.stamp.sec, h.stamp.nanosec = int(sec), int(nanosec)
    return h


def cloud(hdr, xyz, fields):
    """A ``PointCloud2`` of ``n`` points: ``x y z`` (float32) then ``fields``.

    Parameters
    ----------
    hdr : std_msgs.msg.Header
    xyz : ndarray, shape (n, 3)
    fields : list of (name, values (n,), numpy dtype float32 or float64)
    """
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    cols = [("x", xyz[:, 0], np.float32), ("y", xyz[:, 1], np.float32),
            ("z", xyz[:, 2], np.float32)] + list(fields)
    dtype = np.dtype([(name, np.dtype(t).newbyteorder("<")) for name, _, t in cols])
    rec = np.empty(len(xyz), dtype)
    pfs = []
    for name, values, t in cols:
        rec[name] = values
        code, _ = _TYPES[t]
        pfs.append(PointField(name=name, offset=dtype.fields[name][1], datatype=code,
                              count=1))
    msg = PointCloud2(header=hdr, height=1, width=len(xyz), fields=pfs, is_bigendian=False,
                      point_step=dtype.itemsize, row_step=dtype.itemsize * len(xyz),
                      is_dense=bool(np.all(np.isfinite(xyz))))
    msg.data = rec.tobytes()
    return msg


def _points(xyz):
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(xyz, float)]


def _marker(hdr, ns, mid, kind):
    m = Marker(header=hdr, ns=ns, id=mid, type=kind, action=Marker.ADD)
    m.pose.orientation.w = 1.0
    return m


def scene_markers(hdr, snap, poi_strain, scale, thickness, critical):
    """The robot, the cable, the points of interest and the critical point's name.

    Parameters
    ----------
    hdr : std_msgs.msg.Header
    snap : dict
        ``LiveSimulation.snapshot()``: ``shape`` (k, 3), ``shape_strain`` (k,),
        ``poi_xyz`` (P, 3), ``links`` (L, 2, 3), ``link_names``.
    poi_strain : ndarray, shape (P,)
        Strain at the points (colours).
    scale : float
        Strain drawn fully saturated (> 0).
    thickness : float
        Cable line width, m.
    critical : int
        Index of the critical point.
    """
    out = []
    for i, seg in enumerate(np.asarray(snap["links"], float)):
        if np.linalg.norm(seg[1] - seg[0]) < 1e-9:
            continue
        m = _marker(hdr, "robot", i, Marker.LINE_LIST)
        m.scale.x = 0.03
        m.color = _GREY
        m.points = _points(seg)
        m.text = snap["link_names"][i]
        out.append(m)
    line = _marker(hdr, "cable", 0, Marker.LINE_STRIP)
    line.scale.x = float(thickness)
    line.color = _WHITE
    line.points = _points(snap["shape"])
    line.colors = strain_colors(snap["shape_strain"], scale)
    out.append(line)
    pts = _marker(hdr, "points", 0, Marker.SPHERE_LIST)
    pts.scale.x = pts.scale.y = pts.scale.z = 0.6 * float(thickness)
    pts.color = _WHITE
    pts.points = _points(snap["poi_xyz"])
    pts.colors = strain_colors(poi_strain, scale)
    out.append(pts)
    text = _marker(hdr, "critical", 0, Marker.TEXT_VIEW_FACING)
    text.scale.z = 1.5 * float(thickness)
    text.color = _MAGENTA
    p = np.asarray(snap["poi_xyz"][critical], float)
    text.pose.position.x, text.pose.position.y = float(p[0]), float(p[1])
    text.pose.position.z = float(p[2]) + 2.0 * float(thickness)
    text.text = str(snap["point_names"][critical])
    out.append(text)
    return MarkerArray(markers=out)
