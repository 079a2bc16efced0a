"""Observers that record what a run shows (shape, fields, points, robot) and ``frames.npz``.

``frames.npz`` is the contract with ``viz`` (the replay). World frame, SI units; ``n``
frames, a centre line of ``k`` points (``k - 1`` segments), ``nn`` nodes, ``P`` points of
interest, ``L`` links, ``V`` link visuals, ``J`` cable attachments, ``E`` events.

Version 1 (a file without ``version``):

``t`` (n,), ``cable`` (n, k, 3) centre-line points, ``nodes`` (n, nn, 3), ``counted``
(n, k - 1) the counted quantity per centre-line segment (the larger-magnitude of the top and
bottom surface at the segment's middle), ``poi_names`` (P,), ``poi_positions`` (n, P, 3),
``link_names`` (L,), ``links`` (n, L, 2, 3) each link's drawn segment, ``events_t`` (E,)
and ``events_text`` (E,), ``quantity`` () its name.

Version 2 adds (every version-1 key keeps its meaning):

``version`` () int
    2.
``scene_name``, ``scene_description`` () str
    The scene file's stem (``paper_robot``) and its ``scene.description``.
``section_shape`` () str, ``section_size`` (2,)
    ``"rectangle"``, ``"circle"`` or ``"annulus"`` and its extent ``(along y, along z)``, m.
``segment_gap`` (k - 1,) bool
    True for a segment that joins the end of one cable chain to the start of the next
    (``[[cables]]``): not cable, not drawn; its fields are NaN.  The centre line holds 8
    points an element and every chain's end point.
``strain`` (n, k - 1)
    Axial Green-Lagrange strain at the segment's middle, the larger-magnitude of the top
    and bottom surface (z = +-h/2), 1.  (``counted`` is the stress-like field.)
``damage`` (n, k - 1)
    Palmgren-Miner damage accumulated since the first frame, for ``damage_method`` (the
    scene's first mean-stress method): the top and bottom surface of each segment middle
    counted separately (streaming rainflow, residue as half cycles:
    ``cable_sim.fatigue.assessment.cumulative_damage``) over the frames' own samples (every stride-th
    output step), the larger of the two.
``damage_rate`` (n, k - 1)
    ``damage / (t - t[0])``, 1/s: the mean rate since the first frame (0 there).
``damage_method`` () str
    The mean-stress method of ``damage`` (``"goodman"``).
``poi_axis`` (n, P, 3), ``poi_segment`` (P,) int
    The centre-line point at each point of interest's (element, xi), and the index of the
    segment that holds it.
``poi_counted`` (n, P), ``poi_damage`` (n, P)
    The counted quantity and the accumulated damage (as ``damage``) at the points.
``critical_point`` () str
    The shortest-life point when the writer knows it (``save(critical_point=...)``), else
    the point with the largest ``poi_damage`` at the last frame.
``link_poses`` (n, L, 4, 4)
    World pose of every link frame.
``visual_link`` (V,) int, ``visual_kind`` (V,) str, ``visual_origin`` (V, 4, 4),
``visual_size`` (V, 3), ``visual_mesh`` (V,) str, ``visual_color`` (V, 4)
    The links' drawn shapes, each in its link's frame (``visual_link`` indexes
    ``link_names``): the URDF ``<visual>`` elements (``cable_sim.mechanics.visuals``: kinds ``mesh``,
    ``box``, ``cylinder``, ``sphere``; ``visual_size`` is the mesh scale, box edge
    lengths, cylinder ``(radius, length, 0)``, sphere ``(radius, 0, 0)``; ``visual_mesh``
    the absolute path, or the name as written when the file was not found; ``visual_color``
    RGBA in [0, 1], NaN when not given), and kind ``segment`` (``visual_size`` the end
    point, from the origin) for a link with no visual: its ``draw_to``, or the mean of its
    children's joint origins.
``reaction_names`` (J,), ``reaction_force`` (n, J, 3), ``reaction_torque`` (n, J, 3)
    The force (N) and torque about the node (N m) each cable attachment (clamp, bracket)
    applies to its cable node, world frame.
"""

import zipfile
from pathlib import Path

import numpy as np

from cable_sim.mechanics.constraints.dot import Anchor
from cable_sim.mechanics.constraints.reactions import reaction_from_forces
from cable_sim.mechanics.strain import Point, PointEvaluator
from cable_sim.runs.observers import StateBlock

PER_ELEMENT = 8
FRAMES_VERSION = 2


class FrameRecorder:
    """Observer: geometry and fields for replay, every ``stride``-th call."""

    def __init__(self, sim, points, quantity, stride=1, recovery=False):
        self.sim, self.quantity, self.stride = sim, quantity, max(1, int(stride))
        cab = sim.cable
        h = 2.0 * cab.element.section.extent_z
        self._e, self._xi, self.segment_gap, seg_of = _centreline_layout(cab)
        mids = []
        for e in range(cab.n_elements):
            for k in range(PER_ELEMENT):
                xi = (k + 0.5) / PER_ELEMENT
                mids += [Point(f"s{e}_{k}t", e, xi, 0.0, h / 2), Point(f"s{e}_{k}b", e, xi, 0.0, -h / 2)]
        self.points = list(points)
        # one evaluation a frame: the segment middles' surfaces, then the points of interest
        self._fields = PointEvaluator(cab, mids + self.points, recovery, sim.model)
        self._n_mid = len(mids)
        self._seg_of = seg_of
        P = len(self.points)
        zeros = np.zeros(len(self._e) + 2 * P)
        # material points whose positions are drawn: centre line, points, points' axis
        self._pos_e = np.concatenate([self._e] + [[p.element for p in self.points]] * 2).astype(int)
        self._pos_xi = np.concatenate([self._xi] + [[p.xi for p in self.points]] * 2)
        self._pos_y, self._pos_z = zeros.copy(), zeros.copy()
        k = len(self._e)
        self._pos_y[k: k + P] = [p.y for p in self.points]
        self._pos_z[k: k + P] = [p.z for p in self.points]
        self.poi_segment = np.array([seg_of[p.element * PER_ELEMENT + min(int(p.xi * PER_ELEMENT),
                                                                          PER_ELEMENT - 1)]
                                     for p in self.points], int)
        self.parts = sim.robot
        self._ends = _skeleton_ends(self.parts.robot) if self.parts is not None else None
        self._attachments = _attachments(sim)
        self.calls = 0
        self.t, self.cable, self.nodes, self.poi, self.links = [], [], [], [], []
        self.counted_tb, self.strain_tb, self.poi_counted, self.poi_axis, self.poses = [], [], [], [], []
        self.forces, self.torques = [], []
        self.events = []

    def _kept(self):
        """Count a call; whether its state is a frame (every ``stride``-th)."""
        self.calls += 1
        return (self.calls - 1) % self.stride == 0

    def __call__(self, sim, state):
        if self._kept():
            one = StateBlock(np.array([state.t]), state.q[None], state.v[None],
                             state.lam[None])
            self._frames(sim, one)

    def observe(self, sim, block):
        """A block of states at once: the geometry and the fields of its frames in batched
        evaluations (with the block's constraint forces)."""
        keep = np.array([self._kept() for _ in range(len(block.t))], bool)
        if keep.any():
            self._frames(sim, block if keep.all() else block.select(keep))

    def _frames(self, sim, frames):
        frames = frames.with_forces(sim.model)
        self._geometry(sim, frames)
        _, _, qty = self._fields.evaluate(frames.q, frames.lam, frames.v, frames.t,
                                          frames.fc, tensors=False)
        for k in range(len(frames.t)):
            self._add_fields({n: v[k] for n, v in qty.items()})

    def _add_fields(self, qty):
        m = self._n_mid
        self.counted_tb.append(qty[self.quantity][:m].reshape(-1, 2))
        self.strain_tb.append(qty["axial_strain"][:m].reshape(-1, 2))
        self.poi_counted.append(qty[self.quantity][m:])

    def _geometry(self, sim, frames):
        """Centre line, points, nodes, links and the attachments' loads of a block of frames
        (``StateBlock`` with its constraint forces), world frame."""
        cab = sim.cable
        q, t = frames.q, frames.t
        T, k, P = len(t), len(self._e), len(self.points)
        X = cab.element_vectors(q)
        pos = cab.element.positions_at(X, self._pos_e, self._pos_xi, self._pos_y, self._pos_z)
        self.t.extend(np.asarray(t, float).tolist())
        self.cable.extend(pos[:, :k])
        self.poi.extend(pos[:, k: k + P])
        self.poi_axis.extend(pos[:, k + P:])
        # a copy: the block's arrays are the stepper's, not the recorder's
        self.nodes.extend(cab.node_positions(q).copy())
        if self.parts is not None:
            poses = self.parts.link_poses(q, t)
            self.poses.extend(poses)
            p = poses[..., :3, 3]
            ends = np.einsum("tlij,lj->tli", poses[..., :3, :3], self._ends)
            self.links.extend(np.stack([p, p + ends], 2))
        F, tau = np.zeros((T, 0, 3)), np.zeros((T, 0, 3))
        for con, node in self._attachments:
            _, sl = sim.model.force_slices[id(con)]
            f, m = reaction_from_forces(con, q, frames.fc[:, sl], Anchor.of_node(cab, node),
                                        q[:, node: node + 3])
            F, tau = np.concatenate([F, f[:, None]], 1), np.concatenate([tau, m[:, None]], 1)
        self.forces.extend(F)
        self.torques.extend(tau)

    def event(self, t, text):
        """Record a warning or solver event for the replay's log."""
        self.events.append((float(t), str(text)))

    def save(self, path, critical_point=None):
        """Write ``frames.npz`` (version 2, see the module docstring).

        ``critical_point`` is the shortest-life point (``summary["critical_point"]``); without
        it, the point with the largest accumulated damage at the last frame is written.
        """
        scene = self.sim.scene
        n = len(self.t)
        t = np.array(self.t, float)
        names = list(self.parts.robot.order) if self.parts is not None else []
        gap = self.segment_gap
        counted = _per_segment(_larger_magnitude(np.array(self.counted_tb)), self._seg_of, gap)
        strain = _per_segment(_larger_magnitude(np.array(self.strain_tb)), self._seg_of, gap)
        arrays = dict(
            version=np.array(FRAMES_VERSION), t=t, cable=np.array(self.cable),
            nodes=np.array(self.nodes), counted=counted, strain=strain, segment_gap=gap,
            poi_names=np.array([p.name for p in self.points], dtype=str),
            poi_positions=np.array(self.poi).reshape(n, -1, 3),
            poi_axis=np.array(self.poi_axis).reshape(n, -1, 3), poi_segment=self.poi_segment,
            link_names=np.array(names, dtype=str),
            links=np.array(self.links) if self.links else np.zeros((n, 0, 2, 3)),
            link_poses=np.array(self.poses) if self.poses else np.zeros((n, 0, 4, 4)),
            events_t=np.array([e[0] for e in self.events], float),
            events_text=np.array([e[1] for e in self.events], dtype=str),
            quantity=np.array(self.quantity),
            scene_name=np.array(Path(scene.path).stem),
            scene_description=np.array(scene.scene.description),
            section_shape=np.array(self.sim.cable.element.section.shape),
            section_size=np.array([2 * self.sim.cable.element.section.extent_y,
                                   2 * self.sim.cable.element.section.extent_z]),
            reaction_names=np.array([c.name for c, _ in self._attachments], dtype=str),
            reaction_force=np.array(self.forces).reshape(n, -1, 3),
            reaction_torque=np.array(self.torques).reshape(n, -1, 3),
        )
        arrays.update(_visual_arrays(scene, self.parts, self._ends))
        poi_counted = np.array(self.poi_counted).reshape(n, len(self.points))
        arrays["poi_counted"] = poi_counted
        damage = _damage(scene, t, np.array(self.counted_tb), poi_counted)
        if damage is not None:
            seg_damage, poi_damage, method = damage
            arrays["damage"] = _per_segment(seg_damage, self._seg_of, gap)
            elapsed = (t - t[0])[:, None] if n else np.zeros((0, 1))
            with np.errstate(divide="ignore", invalid="ignore"):
                arrays["damage_rate"] = np.where(elapsed > 0, arrays["damage"] / np.where(
                    elapsed > 0, elapsed, 1.0), 0.0)
            arrays["poi_damage"] = poi_damage
            arrays["damage_method"] = np.array(method)
            if critical_point is None and self.points and n:
                critical_point = self.points[int(np.argmax(poi_damage[-1]))].name
        arrays["critical_point"] = np.array(critical_point or "")
        save_npz(path, arrays)


def save_npz(path, arrays):
    """An ``.npz`` (``np.load`` reads it) deflated at level 1: the paper scene's 4001 frames
    in 0.9 s and 33.3 MB, where ``np.savez_compressed`` (level 6) takes 1.6 s for 32.7 MB."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for name, value in arrays.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)


def _centreline_layout(cab):
    """Element and xi of every centre-line point, the gap flags, and element segment -> index.

    8 points an element, then the chain's end point; a chain's end joins the next chain's
    start by a gap segment.  Returns ``(e (k,), xi (k,), gap (k - 1,), seg_of (ne * 8,))``
    where ``seg_of`` gives the centre-line segment each element segment starts.
    """
    e_list, xi_list, chain, seg_of = [], [], [], []
    first_element = 0
    for c, shape in enumerate(cab.shapes):
        count = shape.elements          # (not nodes - 1: ancf3333 has 3 nodes an element)
        for e in range(first_element, first_element + count):
            for k in range(PER_ELEMENT):
                seg_of.append(len(e_list))
                e_list.append(e)
                xi_list.append(k / PER_ELEMENT)
                chain.append(c)
        e_list.append(first_element + count - 1)
        xi_list.append(1.0)
        chain.append(c)
        first_element += count
    chain = np.array(chain)
    return np.array(e_list, int), np.array(xi_list), chain[1:] != chain[:-1], np.array(seg_of, int)


def _larger_magnitude(tb):
    """Of ``(..., 2)`` top/bottom values, the one of larger magnitude, shape ``(...)``."""
    return np.where(np.abs(tb[..., 0]) >= np.abs(tb[..., 1]), tb[..., 0], tb[..., 1])


def _per_segment(values, seg_of, gap):
    """Element-segment values ``(n, ne * 8)`` on the centre line's segments ``(n, k - 1)``."""
    out = np.full((values.shape[0], gap.size), np.nan)
    out[:, seg_of] = values
    return out


def _damage(scene, t, counted_tb, poi_counted):
    """Accumulated damage per element segment (larger of top and bottom) and per point, for
    the scene's first mean-stress method; None without a [fatigue] section (a ``run``)."""
    from cable_sim.fatigue.assessment import cumulative_damage
    from cable_sim.runs.life import make_curve, material
    fat = scene.fatigue
    n = len(t)
    if n == 0 or not scene.fatigue_given:
        return None
    method = fat.methods[0]
    curve, mat = make_curve(fat), material(fat)

    def damage(series):
        # a colour needs no more than 250 updates over the run (the history's columns: 1000)
        return cumulative_damage(series, curve, method, mat, stress_factor=fat.stress_factor,
                                 hysteresis=fat.hysteresis, max_updates=250)
    seg = damage(counted_tb.reshape(n, -1))
    poi = damage(poi_counted) if poi_counted.shape[1] else poi_counted.copy()
    return seg.reshape(n, -1, 2).max(axis=2), poi, method


def _skeleton_ends(robot):
    """Each link's drawn segment end in its own frame: ``draw_to``, else its children's mean."""
    ends = []
    for name in robot.order:
        ln = robot.links[name]
        if ln.length_hint is not None and np.any(ln.length_hint):
            ends.append(np.asarray(ln.length_hint, float))
            continue
        kids = [robot.links[c].origin for c in robot.children(name)]
        ends.append(np.mean(kids, axis=0) if kids else np.zeros(3))
    return np.array(ends).reshape(-1, 3)


def _visual_arrays(scene, parts, ends):
    """The ``visual_*`` arrays: URDF visuals, and a segment for every link without one."""
    visuals = []  # (link index, kind, origin, size, mesh, colour)
    if parts is not None:
        order = list(parts.robot.order)
        if scene.robot.urdf:
            from cable_sim.mechanics.visuals import read_visuals
            for v in read_visuals(scene.robot.urdf).visuals:
                if v.link in order:
                    visuals.append((order.index(v.link), v.kind, v.origin, v.size, v.mesh, v.color))
        drawn = {v[0] for v in visuals}
        for i, end in enumerate(ends):
            if i not in drawn and np.any(end):
                visuals.append((i, "segment", np.eye(4), end, "", np.full(4, np.nan)))
    return dict(
        visual_link=np.array([v[0] for v in visuals], int),
        visual_kind=np.array([v[1] for v in visuals], dtype=str),
        visual_origin=np.array([v[2] for v in visuals], float).reshape(-1, 4, 4),
        visual_size=np.array([v[3] for v in visuals], float).reshape(-1, 3),
        visual_mesh=np.array([v[4] for v in visuals], dtype=str),
        visual_color=np.array([v[5] for v in visuals], float).reshape(-1, 4),
    )


def _attachments(sim):
    """``(constraint, node offset)`` of every cable-node attachment."""
    return [(c, int(c.role.node)) for c in sim.model.constraints
            if c.role.kind in ("clamp", "bracket")]
