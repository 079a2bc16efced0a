"""The scene's sections: one frozen dataclass per TOML table, its fields the table's keys.

SI units throughout; every vector in the world frame unless a key says otherwise; angles in
radians.  ``[[name]]`` tables (arrays of tables) are tuples of their dataclass in ``Scene``.
"""

import math
from dataclasses import dataclass

from cable_sim.fatigue.methods import COMPRESSIVE_MEAN, MEAN_STRESS_METHODS
from cable_sim.mechanics.elements.registry import ELEMENT_KINDS, INTEGRATIONS
from cable_sim.mechanics.section import Section
from cable_sim.mechanics.strain import QUANTITIES
from cable_sim.scene.dress import (ChecksSpec, ClipSpec, ContactSpec, MountSpec, ShapeSpec,
                                   SpringSpec)
from cable_sim.scene.schema import REQUIRED, key

#: Bounds of physical magnitudes (SI): beyond them a value is a typo or a unit slip, and
#: the arithmetic would overflow before the solver could say why.
MAX_LENGTH = 1e4        # m: cable lengths, positions
MAX_SECTION = 10.0      # m: section sizes
MAX_MODULUS = 1e13      # Pa: 50 times diamond's
MAX_DENSITY = 1e5       # kg/m^3: 4 times osmium's
MAX_GRAVITY = 1e3       # m/s^2: 100 g
MAX_FORCE = 1e9         # N
MAX_TIME = 1e7          # s: 116 days of simulated time

#: Largest mesh a scene may ask for.  Memory would allow 20000 elements on the sparse path
#: (about 1 GB), but the installed-state solver does not get there: its Newton tolerance
#: (1e-10 m on the corrections) meets the round-off floor of the tangent, whose condition
#: number grows as n^4, between 300 and 1000 elements (a 1000-element cable under no load
#: at all already fails).  500 is the largest mesh verified to build, solve and step
#: (tests/cli/test_bad_input.py::test_largest_mesh_runs); a thick, short mesh may fail
#: below it, with exit 3 and a message saying why.
MAX_ELEMENTS = 500


@dataclass(frozen=True)
class SceneSpec:
    """``[scene]``: what is simulated and for how long."""

    kind: str = key("str", REQUIRED, "static or dynamic", ("static", "dynamic"))
    duration: float = key("float", 0.0, "simulated time of a dynamic scene, s (0: a robot "
                          "scene's whole trajectory)", low=0.0, high=MAX_TIME)
    gravity: tuple = key("vec3", [0.0, 0.0, -9.81], "gravitational acceleration, world "
                         "frame, m/s^2", high=MAX_GRAVITY)
    description: str = key("str", "", "free text")


@dataclass(frozen=True)
class CableSpec:
    """``[cable]``: the first cable (chain 0), its section, material and reference shape."""

    length: float = key("float", REQUIRED, "reference length, m", positive=True,
                        high=MAX_LENGTH)
    elements: int = key("int", REQUIRED, "number of beam elements", low=1, high=MAX_ELEMENTS)
    element: str = key("str", "ancf_cable", "element kind: ancf_cable (position and tangent "
                       "a node; no twist: the cheapest for a given bending-strain accuracy), "
                       "ancf3333 (three nodes with section vectors: torsion and the full "
                       "strain tensor), ancf3243 (the paper's element)", tuple(ELEMENT_KINDS))
    section: str = key("str", "rectangle", "cross-section shape", ("rectangle", "circle",
                                                                   "annulus"))
    width: float = key("float", 0.0, "rectangle: size along the section's y (width), m",
                       low=0.0, high=MAX_SECTION)
    height: float = key("float", 0.0, "rectangle: size along the section's z (height), m",
                        low=0.0, high=MAX_SECTION)
    diameter: float = key("float", 0.0, "circle or annulus: outer diameter, m", low=0.0,
                          high=MAX_SECTION)
    inner_diameter: float = key("float", 0.0, "annulus: inner diameter, m", low=0.0,
                                high=MAX_SECTION)
    density: float = key("float", REQUIRED, "kg/m^3", positive=True, high=MAX_DENSITY)
    youngs_modulus: float = key("float", REQUIRED, "Pa", positive=True, high=MAX_MODULUS)
    shear_modulus: float = key("float", REQUIRED, "Pa; Poisson's ratio is E/(2G) - 1",
                               positive=True, high=MAX_MODULUS)
    damping: float = key("float", 0.0, "Kelvin-Voigt retardation time on the strain rate, s",
                         low=0.0, high=1e3)
    integration: str = key("str", "default", "stiffness integration scheme of the element "
                           "(default: the element's recommended one; see docs)",
                           ("default",) + tuple(sorted({i for v in INTEGRATIONS.values()
                                                        for i in v})))
    strain_recovery: str = key("str", "auto", "strain at the points: pointwise from the "
                               "element, recovered from element mid-points, or at a held "
                               "cable end from the support's reaction (auto: midpoint for "
                               "ancf3243, reaction for ancf_cable and ancf3333)",
                               ("auto", "pointwise", "midpoint", "reaction"))
    curvature: float = key("float", 0.0, "reference (stress-free) curvature, 1/m: an arc from "
                           "origin starting along axis, bending towards axis x width",
                           low=-1e6, high=1e6)
    origin: tuple = key("vec3", [0.0, 0.0, 0.0], "first node's reference position, world, m",
                        high=MAX_LENGTH)
    axis: tuple = key("vec3", [1.0, 0.0, 0.0], "reference direction of a straight cable, world")
    width_direction: tuple = key("vec3", [0.0, 1.0, 0.0], "section y direction, world")
    min_bend_radius: float = key("float", 0.0, "smallest bend radius the cable maker allows, "
                                 "m; a run bending it tighter warns (0: 7.5 times the "
                                 "section's largest dimension, the usual rule for robot "
                                 "cables of 7.5 to 10 d)", low=0.0, high=MAX_LENGTH)


@dataclass(frozen=True)
class ChainSpec:
    """``[[cables]]``: a further cable (chain), same section and material as ``[cable]``."""

    length: float = key("float", REQUIRED, "reference length, m", positive=True,
                        high=MAX_LENGTH)
    elements: int = key("int", REQUIRED, "number of beam elements", low=1, high=MAX_ELEMENTS)
    origin: tuple = key("vec3", [0.0, 0.0, 0.0], "first node's reference position, world, m",
                         high=MAX_LENGTH)
    axis: tuple = key("vec3", [1.0, 0.0, 0.0], "reference direction, world")
    width_direction: tuple = key("vec3", [0.0, 1.0, 0.0], "section y direction, world")
    curvature: float = key("float", 0.0, "reference curvature in the x-z plane, 1/m",
                           low=-1e6, high=1e6)
    start_link: str = key("str", "", "link or 'ground' holding the first node ('' free)")
    start_mode: str = key("str", "clamp", "clamp or bracket", ("clamp", "bracket"))
    end_link: str = key("str", "", "link or 'ground' holding the last node ('' free)")
    end_mode: str = key("str", "bracket", "clamp or bracket", ("clamp", "bracket"))


@dataclass(frozen=True)
class CableJointSpec:
    """``[[cable_joints]]``: two chain ends joined through a small dummy body (the paper's
    cable-to-cable coupling); the ends must coincide in the reference configuration."""

    a: tuple = key("end", REQUIRED, "[cable index, 'start' or 'end'] (0 is [cable])")
    b: tuple = key("end", REQUIRED, "[cable index, 'start' or 'end']")
    mass: float = key("float", 1e-3, "dummy body mass, kg", positive=True)
    inertia: float = key("float", 1e-9, "dummy body inertia (each axis), kg m^2", positive=True)


@dataclass(frozen=True)
class ClampSpec:
    """``[clamp]``: how the first node is held in a scene without a robot."""

    mode: str = key("str", "full", "coordinates clamped at the first node: all of them, the "
                    "position, or the position and r_x's direction (the section gradients "
                    "then stay free: with ancf3243 the section can shear at the support and "
                    "twist about the axis, a mechanism a static solve cannot settle)",
                    ("full", "position", "position_axis"))
    motion: str = key("str", "fixed", "prescribed clamp motion", ("fixed", "swing", "spin"))
    axis: tuple = key("vec3", [0.0, 1.0, 0.0], "rotation axis through the clamp, world")
    angle: float = key("float", math.pi / 2, "swing amplitude, rad", low=-100.0, high=100.0)
    swing_time: float = key("float", 1.0, "duration of the swing out and back, s",
                            positive=True, high=MAX_TIME)
    start: float = key("float", 0.0, "start time of the swing, s", low=0.0, high=MAX_TIME)
    rate: float = key("float", 0.0, "spin rate, rad/s", low=-1e4, high=1e4)
    ramp: float = key("float", 0.5, "spin-up time, s", low=0.0, high=MAX_TIME)


@dataclass(frozen=True)
class LoadSpec:
    """``[load]``: point loads on the cable's free end."""

    tip_force: tuple = key("vec3", [0.0, 0.0, 0.0], "force on the free end node (the last "
                           "node of the last cable), world frame, N", high=MAX_FORCE)
    tip_displacement: tuple = key("vec3", [0.0, 0.0, 0.0], "with release: hold the free end "
                                  "this far from its reference position (world, m)",
                                  high=MAX_LENGTH)
    release: bool = key("bool", False, "hold the tip force (or tip displacement) for the "
                        "installed state, then release it at t = 0 (a clamped-cable test)")


@dataclass(frozen=True)
class SolverSpec:
    """``[solver]``: time step, integrator and linear-algebra settings."""

    dt: float = key("float", 1e-3, "time step, s", low=1e-9, high=1.0)
    rho_inf: float = key("float", 0.8, "generalized-alpha spectral radius at infinity",
                         low=0.0, high=1.0)
    tol: float = key("float", 1e-8, "Newton tolerance on coordinate corrections",
                     positive=True, high=1.0)
    constraint_tol: float = key("float", 1e-10, "largest accepted constraint violation, m",
                                positive=True, high=1.0)
    newton: str = key("str", "modified", "Jacobian reuse", ("modified", "full"))
    linear: str = key("str", "auto", "linear algebra of the iteration matrix: dense, "
                      "banded (LAPACK band LU of the reordered KKT matrix), sparse (SuperLU), "
                      "or auto: banded where its band is narrow, else dense up to 300 "
                      "unknowns, else sparse (cable_sim/mechanics/model.py)",
                      ("auto", "dense", "banded", "sparse"))
    kernels: str = key("str", "auto", "element and Newton kernels: numba (compiled), numpy, "
                       "or auto: numba when the run's steps repay loading them (about 0.4 s "
                       "of CPU, against 0.5 ms + 10 us x elements saved a step; "
                       "cable_sim/runs/kernel_choice.py), numpy otherwise",
                       ("auto", "numba", "numpy"))
    error_estimate: str = key("str", "auto", "companion runs for the error estimate (auto: "
                              "coarse, one companion on half the elements at twice the step; "
                              "both: at twice the step and on twice the elements)",
                              ("auto", "coarse", "both", "step_doubling", "mesh_doubling",
                               "none"))
    max_error: float = key("float", 0.1, "error estimate of the life (or, without a life, of "
                           "the reactions) above which the run warns, naming the mesh that "
                           "would meet it (relative)", positive=True, high=1e3)
    max_strain: float = key("float", 0.3, "largest principal Green-Lagrange strain a run may "
                            "reach; beyond it the run stops (exit 3): the St. Venant-Kirchhoff "
                            "material turns unstable in compression at -1/3; above 0.1 "
                            "(beyond small strain) the summary warns", positive=True,
                            high=10.0)
    output_every: int = key("int", 1, "record every n-th step (fatigue counts every step "
                            "whatever this says)", low=1)


@dataclass(frozen=True)
class RobotSpec:
    """``[robot]``: where the robot's description comes from and how links are modelled."""

    urdf: str = key("path", "", "URDF file describing the robot (relative to the scene file)")
    mode: str = key("str", "auto", "driven links as moving frames (auto) or as rigid bodies",
                    ("auto", "dynamic"))
    base_origin: tuple = key("vec3", [0.0, 0.0, 0.0], "world position of the root link, m",
                             high=MAX_LENGTH)
    undriven: str = key("str", "hold", "joints the trajectory does not drive whose links "
                        "carry no mass: held at their installation value (mount.joints, "
                        "default 0) with a notice, or an error naming them (an undriven link "
                        "with mass swings freely)", ("hold", "error"))


@dataclass(frozen=True)
class LinkSpec:
    """``[[links]]``: one link of an inline robot and the joint to its parent."""

    name: str = key("str", REQUIRED, "link name")
    parent: str = key("str", "", "parent link ('' for the root)")
    joint: str = key("str", "", "name of the joint to the parent")
    type: str = key("str", "fixed", "joint type", ("fixed", "revolute", "continuous",
                                                   "prismatic"))
    origin: tuple = key("vec3", [0.0, 0.0, 0.0], "joint origin in the parent link frame, m",
                         high=MAX_LENGTH)
    rpy: tuple = key("vec3", [0.0, 0.0, 0.0], "joint frame roll-pitch-yaw in the parent "
                     "frame, rad")
    axis: tuple = key("vec3", [0.0, 0.0, 1.0], "joint axis in the joint frame")
    mass: float = key("float", 0.0, "kg", low=0.0, high=1e6)
    com: tuple = key("vec3", [0.0, 0.0, 0.0], "centre of mass in the link frame, m",
                     high=MAX_LENGTH)
    inertia: tuple = key("floats", [0.0, 0.0, 0.0], "about the com, link axes: [Ixx, Iyy, "
                         "Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2", high=1e8)
    velocity_limit: float = key("float", 0.0, "joint velocity limit (0: none), rad/s or m/s",
                                low=0.0)
    effort_limit: float = key("float", 0.0, "joint effort limit (0: none), N m or N", low=0.0)
    lower: float = key("float", None, "lower position limit (none if absent), rad or m")
    upper: float = key("float", None, "upper position limit (none if absent), rad or m")
    draw_to: tuple = key("vec3", [0.0, 0.0, 0.0], "end of the link's drawn segment, link "
                         "frame, m")


@dataclass(frozen=True)
class TrajectorySpec:
    """``[trajectory]``: the robot's joint motion (waypoints, a CSV or a bag)."""

    joints: tuple = key("strs", [], "joint names of the columns")
    times: tuple = key("floats", [], "waypoint times, s", high=MAX_TIME)
    positions: tuple = key("rows", [], "one list of joint positions per waypoint, rad or m",
                           high=1e6)
    velocities: tuple = key("rows", [], "optional waypoint velocities (same shape)", high=1e6)
    csv: str = key("path", "", "CSV file t,<joint names...> (relative to the scene file); "
                   "replaces the waypoints")
    bag: str = key("path", "", "rosbag2 folder or .mcap with the trajectory (relative to "
                   "the scene file); replaces the waypoints")
    topic: str = key("str", "joint_trajectory", "topic of the trajectory in the bag")
    interpolation: str = key("str", "auto", "C2 interpolation: quintic (rest-to-rest moves "
                             "between waypoints unless velocities are given), cubic (a spline "
                             "through the samples), auto (quintic for waypoints at least 0.1 s "
                             "apart, cubic for denser samples: a recording)",
                             ("auto", "quintic", "cubic"))
    repeat: int = key("int", 1, "number of repeats of the motion cycle (the scene's waypoints, "
                      "or the whole CSV or bag recording); the last is counted, so a repeated "
                      "motion must end where it starts", low=1, high=1_000_000)


@dataclass(frozen=True)
class AttachSpec:
    """``[attach]``: what holds the first cable's ends in a robot scene."""

    start_link: str = key("str", "ground", "link (or ground) holding the cable's first node")
    start_mode: str = key("str", "clamp", "clamp (all nodal coordinates) or bracket (Eq. 9, "
                          "6 DOF)", ("clamp", "bracket"))
    end_link: str = key("str", "", "link holding the last node ('' leaves it free)")
    end_mode: str = key("str", "bracket", "clamp or bracket", ("clamp", "bracket"))


@dataclass(frozen=True)
class FatigueSpec:
    """``[fatigue]``: the counted quantity, the life curve and the mean-stress data."""

    quantity: str = key("str", "abs_max_principal", "the counted quantity", tuple(QUANTITIES))
    stress_factor: float = key("float", 1.0, "multiplier from the counted cable quantity to "
                               "the quantity the curve describes", positive=True)
    curve: str = key("str", "basquin", "life curve", ("basquin", "strain_life"))
    m: float = key("float", 5.0, "Basquin inverse slope", positive=True)
    Sc: float = key("float", 100e6, "Basquin reference stress at Nc, Pa", positive=True)
    Nc: float = key("float", 1e6, "Basquin reference life, cycles", positive=True)
    on: str = key("str", "amplitude", "Sc and Sd are amplitudes or ranges",
                  ("amplitude", "range"))
    Sd: float = key("float", 0.0, "endurance limit (0: none), Pa", low=0.0)
    m2: float = key("float", 0.0, "Haibach slope below the endurance limit (0: no damage "
                    "below)", low=0.0)
    E: float = key("float", 0.0, "strain-life: Young's modulus of the curve's material, Pa",
                   low=0.0)
    sigma_f: float = key("float", 0.0, "fatigue strength coefficient sigma_f' (strain-life, "
                         "Morrow), Pa", low=0.0)
    b: float = key("float", -0.1, "fatigue strength exponent (strain-life), < 0")
    eps_f: float = key("float", 0.0, "fatigue ductility coefficient (strain-life)", low=0.0)
    c: float = key("float", -0.6, "fatigue ductility exponent (strain-life), < 0")
    Su: float = key("float", 0.0, "ultimate strength (Goodman, Gerber), Pa", low=0.0)
    Sy: float = key("float", 0.0, "yield strength (Soderberg), Pa", low=0.0)
    gamma: float = key("float", 0.5, "Walker exponent, in (0, 1]")
    methods: tuple = key("strs", [], "mean-stress corrections to compare (default: goodman, "
                         "gerber and none when fatigue.Su is given, else none)",
                         tuple(MEAN_STRESS_METHODS))
    compressive_mean: str = key("str", "tension_only", "goodman, gerber and soderberg at a "
                                "mean sigma_m < 0: tension_only clips it to zero (no credit); "
                                "credit carries the formula into compression, a longer life "
                                "(goodman sigma_a / (1 - sigma_m/Su), gerber sigma_a / (1 + "
                                "(sigma_m/Su)^2)), as commercial tools' plain Goodman and "
                                "Gerber and the paper's Table 3",
                                COMPRESSIVE_MEAN)
    hysteresis: float = key("float", 0.0, "rainflow hysteresis gate, units of the scaled "
                            "quantity", low=0.0)
    closed: bool = key("bool", False, "count a non-repeating run as one closed cycle")
    default_points: bool = key("bool", True, "include the default points of interest: every "
                               "element's ends and middle, at the top, bottom and both sides "
                               "of the section, on every chain")
    cycle_time: float = key("float", 0.0, "duration of one motion cycle in operation, s, for "
                            "lives in hours (0: the trajectory's cycle, or the counted window)",
                            low=0.0, high=MAX_TIME)
    hours_per_year: float = key("float", 4000.0, "operating hours per year, for lives in years "
                                "(default: two 8-hour shifts on 250 days)", positive=True,
                                high=8766.0)
    source: str = key("str", "", "where the curve's data come from (free text)")


@dataclass(frozen=True)
class PointSpec:
    """``[[points]]``: a point of interest added to the defaults, by arc length.

    Give the fibre by ``angle`` around the section (0 the top, +z; pi/2 the +y side), which
    puts the point on the surface, or by the section offsets ``y``, ``z``; neither: the top.
    """

    name: str = key("str", REQUIRED, "point name")
    s: float = key("float", REQUIRED, "arc length from the chain's first node, m", low=0.0)
    chain: int = key("int", 0, "cable the point is on (0 is [cable], 1 the first [[cables]])",
                     low=0)
    angle: float = key("float", None, "angle around the section from its top (+z) towards "
                       "+y, rad: the surface fibre there")
    y: float = key("float", None, "section offset along the width, m (instead of angle)")
    z: float = key("float", None, "section offset along the height, m (instead of angle)")


#: TOML table name -> (Scene attribute, dataclass, is an array of tables), in file order.
SECTIONS = {
    "scene": ("scene", SceneSpec, False),
    "cable": ("cable", CableSpec, False),
    "cables": ("cables", ChainSpec, True),
    "cable_joints": ("cable_joints", CableJointSpec, True),
    "clamp": ("clamp", ClampSpec, False),
    "load": ("load", LoadSpec, False),
    "solver": ("solver", SolverSpec, False),
    "robot": ("robot", RobotSpec, False),
    "links": ("links", LinkSpec, True),
    "trajectory": ("trajectory", TrajectorySpec, False),
    "attach": ("attach", AttachSpec, False),
    "fatigue": ("fatigue", FatigueSpec, False),
    "points": ("points", PointSpec, True),
    "clips": ("clips", ClipSpec, True),
    "mount": ("mount", MountSpec, False),
    "springs": ("springs", SpringSpec, True),
    "contact": ("contact", ContactSpec, False),
    "shapes": ("shapes", ShapeSpec, True),
    "checks": ("checks", ChecksSpec, False),
}


@dataclass(frozen=True)
class Scene:
    """A loaded, validated scene: every section with every key (defaults filled in).

    ``path`` is the scene file as given; file keys (``robot.urdf``, ``trajectory.csv``,
    ``trajectory.bag``) hold absolute paths.  Make variants with ``cable_sim.scene.variant``
    (which re-runs every check), never by editing.
    """

    path: str
    scene: SceneSpec
    cable: CableSpec
    cables: tuple
    cable_joints: tuple
    clamp: ClampSpec
    load: LoadSpec
    solver: SolverSpec
    robot: RobotSpec
    links: tuple
    trajectory: TrajectorySpec
    attach: AttachSpec
    fatigue: FatigueSpec
    points: tuple
    clips: tuple = ()
    mount: MountSpec = MountSpec()
    springs: tuple = ()
    contact: ContactSpec = ContactSpec()
    shapes: tuple = ()
    checks: ChecksSpec = ChecksSpec()
    #: the file has a ``[fatigue]`` section (else its curve is only the schema's default)
    fatigue_given: bool = False
    #: the sections the file gives (``[attach]`` and ``[clamp]`` give way to ``[[clips]]``)
    given: frozenset = frozenset()

    @property
    def section_spec(self):
        """The cable's cross-section (``cable_sim.mechanics.section.Section``)."""
        c = self.cable
        return Section(c.section, c.width, c.height, c.diameter, c.inner_diameter)

    @property
    def has_robot(self):
        """True for a robot scene (inline ``[[links]]`` or ``robot.urdf``)."""
        return bool(self.links) or bool(self.robot.urdf)

    @property
    def routed(self):
        """True when ``[[clips]]`` give the route (the installed state is mounted)."""
        return bool(self.clips)

    @property
    def dynamic(self):
        """True for a dynamic scene."""
        return self.scene.kind == "dynamic"
