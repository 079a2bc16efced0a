"""The dress pack's sections: its route (holding points), mounting, retraction springs,
contact with the robot and the checks a dress-pack engineer reads first.

A cable is *manufactured* in its stress-free shape (``[cable]``: straight, or an arc) and
*routed*: ``[[clips]]`` give every holding point as a link, a pose in that link's frame and
the arc length ``s`` where it holds the cable (the route's ends are clips at ``s = 0`` and
``s = length``).  The installed state is solved by mounting (``[mount]``): the holds move
from where the manufactured shape has them to their places on the robot at its pose at
t = 0, in displacement steps, then springs, gravity and contact are switched on.
"""

from dataclasses import dataclass

from cable_sim.scene.schema import REQUIRED, key

#: Holding modes of a clip: name -> what it holds.
CLIP_MODES = {
    "fixed": "position and section orientation (the paper's bracket; with ancf_cable, which "
             "has no twist, position and tangent)",
    "pinned": "position only (a ball joint)",
    "swivel": "position and tangent: free to turn about the cable axis (a swivel bracket)",
    "sliding": "the cable passes through a guide sleeve: the material point at the guide is "
               "free (its arc length is a coordinate), held on the guide point with its "
               "tangent along the guide axis",
    "ring": "the cable passes through a ring: as sliding, its direction free",
}


@dataclass(frozen=True)
class ClipSpec:
    """``[[clips]]``: a holding point of the route (clamp, clip, bracket, swivel, guide)."""

    name: str = key("str", REQUIRED, "clip name (its reactions are reported under it)")
    s: float = key("float", REQUIRED, "arc length along the cable where it holds, m (0 and "
                   "the cable's length are its ends; for a sliding guide, where the cable is "
                   "at the guide when mounted)", low=0.0)
    chain: int = key("int", 0, "cable the clip holds (0 is [cable])", low=0)
    link: str = key("str", "ground", "link holding it, or 'ground' (the world)")
    mode: str = key("str", "fixed", "what it holds: " + "; ".join(f"{k}: {v}" for k, v in
                                                                  CLIP_MODES.items()),
                    tuple(CLIP_MODES))
    position: tuple = key("vec3", [0.0, 0.0, 0.0], "position in the link's frame, m",
                          high=1e4)
    tangent: tuple = key("vec3", [1.0, 0.0, 0.0], "cable direction (increasing s) at the "
                         "hold, link frame")
    width: tuple = key("vec3", [0.0, 1.0, 0.0], "section width (y) direction at the hold, "
                       "link frame (made normal to the tangent)")


@dataclass(frozen=True)
class MountSpec:
    """``[mount]``: how the routed cable is mounted (the installed state of a routed scene)."""

    steps: int = key("int", 8, "displacement steps of the mounting continuation (halved "
                     "where Newton fails)", low=1, high=10000)
    align: bool = key("bool", True, "lay the manufactured cable out from the first clip of "
                      "each chain (its pose and arc length) before mounting; false: from "
                      "[cable] origin and axis")
    joints: tuple = key("strs", [], "joints the trajectory does not drive, held at these "
                        "installation values (robot.undriven = 'hold')")
    positions: tuple = key("floats", [], "their installation values, rad or m (default 0)",
                           high=1e6)


@dataclass(frozen=True)
class SpringSpec:
    """``[[springs]]``: a retraction spring between a link point and a cable point."""

    name: str = key("str", REQUIRED, "spring name (its force history is an output)")
    s: float = key("float", REQUIRED, "arc length of the cable point it pulls, m", low=0.0)
    chain: int = key("int", 0, "cable of that point", low=0)
    link: str = key("str", "ground", "link (or ground) holding the spring's other end")
    position: tuple = key("vec3", [0.0, 0.0, 0.0], "that end in the link's frame, m",
                          high=1e4)
    law: str = key("str", "linear", "linear: preload + stiffness (length - free_length); "
                   "constant: preload at any length (a constant-force retractor)",
                   ("linear", "constant"))
    stiffness: float = key("float", 0.0, "spring rate, N/m", low=0.0, high=1e9)
    preload: float = key("float", 0.0, "force at free_length (linear) or the force "
                         "(constant), N; positive pulls the cable towards the link", low=-1e9,
                         high=1e9)
    free_length: float = key("float", 0.0, "length at which the force is the preload, m "
                             "(linear law)", low=0.0, high=1e4)
    min_length: float = key("float", 0.0, "travel limit: shortest length (0: none), m",
                            low=0.0, high=1e4)
    max_length: float = key("float", 0.0, "travel limit: longest length (0: none), m",
                            low=0.0, high=1e4)
    stop_stiffness: float = key("float", 1e5, "stiffness of the travel stops, N/m",
                                positive=True, high=1e12)
    damping: float = key("float", 0.0, "viscous damping along the spring, N s/m", low=0.0,
                         high=1e9)


@dataclass(frozen=True)
class ContactSpec:
    """``[contact]``: penalty contact of the cable with the robot's links and between chains."""

    enabled: bool = key("bool", False, "contact forces on (the shapes: [[shapes]], and the "
                        "URDF's <collision> with contact.urdf)")
    urdf: bool = key("bool", True, "read link shapes from the URDF's <collision>: boxes, "
                     "cylinders, spheres, capsules; a mesh becomes the capsule fitted to its "
                     "bounding box when the mesh file is present")
    links: tuple = key("strs", [], "only these links' URDF shapes (default: every link)")
    stiffness: float = key("float", 1e6, "penalty stiffness per metre of cable, N/m^2 (force "
                           "per unit length per metre of penetration)", positive=True,
                           high=1e14)
    damping: float = key("float", 0.0, "normal damping per metre of cable, N s/m^2 "
                         "(in contact only)", low=0.0, high=1e12)
    friction: float = key("float", 0.0, "Coulomb friction coefficient (regularised)",
                          low=0.0, high=10.0)
    slip_velocity: float = key("float", 1e-3, "friction regularisation: the sliding speed "
                               "at which friction reaches 71 % of mu N, m/s",
                               positive=True, high=10.0)
    points: int = key("int", 4, "contact points per element, at least (none within 3 "
                      "thicknesses of a fixed or swivel clip along the cable: the clip holds "
                      "it there)", low=1, high=64)
    spacing: float = key("float", 0.0, "largest distance between contact points along the "
                         "cable, m: elements longer than points x spacing get more points, so "
                         "a coarse mesh resolves a contact patch as a fine one (0: the "
                         "cable's radius)", low=0.0, high=10.0)
    tolerance: float = key("float", 0.0, "penetration that is warned about, m (0: a tenth "
                           "of the cable's thickness)", low=0.0, high=1.0)


@dataclass(frozen=True)
class ShapeSpec:
    """``[[shapes]]``: a contact shape on a link (or the ground), in the link's frame."""

    link: str = key("str", "ground", "link (or ground) carrying the shape")
    kind: str = key("str", "capsule", "shape", ("capsule", "cylinder", "box", "sphere"))
    position: tuple = key("vec3", [0.0, 0.0, 0.0], "centre in the link frame, m", high=1e4)
    rpy: tuple = key("vec3", [0.0, 0.0, 0.0], "orientation (roll-pitch-yaw) in the link "
                     "frame: the axis of a capsule or cylinder is its z", high=100.0)
    radius: float = key("float", 0.0, "capsule, cylinder, sphere: radius, m", low=0.0,
                        high=1e3)
    length: float = key("float", 0.0, "capsule, cylinder: length along z (a capsule's "
                        "between its hemisphere centres), m", low=0.0, high=1e3)
    size: tuple = key("vec3", [0.0, 0.0, 0.0], "box: edge lengths along x, y, z, m",
                      high=1e3)


@dataclass(frozen=True)
class ChecksSpec:
    """``[checks]``: the warnings a dress-pack engineer reads first (see README)."""

    taut_ratio: float = key("float", 0.97, "warn when a span's end-to-end distance exceeds "
                            "this fraction of its length along the cable (between holds)",
                            positive=True, high=2.0)
    limits: bool = key("bool", True, "check drive torques, positions and peak velocities "
                       "against the robot description's limits, and its inertias")
    velocity_samples: int = key("int", 2000, "samples of the trajectory for its peak joint "
                                "velocities", low=10, high=10_000_000)
