"""The force and torque a constraint applies to one of its anchors, from its multipliers."""

import numpy as np

from cable_sim.mechanics.frames import cross


def _direction_offsets(anchor):
    if anchor.kind == "node":
        return [off for name, off in anchor.vectors.items() if name != "r"]
    return [anchor.offset + 3 * k for k in range(1, 4)]


def reaction_from_forces(con, q, Fgen, anchor, point):
    """Force and torque (about ``point``) on one anchor from the constraint's generalized
    forces ``Fgen`` on its own coordinates (``con.cols`` order), world frame.

    The force is the part on the anchor's position coordinates, the torque ``sum_k a_k x F_k``
    over its direction vectors (body axes, or a node's gradients) plus the force's moment.
    Leading dims of ``q`` (..., n), ``Fgen`` (..., k) and ``point`` (..., 3) (e.g. time)
    broadcast.
    """
    pos = {int(c): i for i, c in enumerate(con.cols)}
    base = anchor.offset

    def part(off):
        return Fgen[..., [pos[off + a] for a in range(3)]]
    F = part(base) if base in pos else np.zeros(np.shape(Fgen)[:-1] + (3,))
    tau = np.zeros_like(F)
    for off in _direction_offsets(anchor):
        if off in pos:   # a constraint may act on some direction vectors only
            tau = tau + cross(q[..., off: off + 3], part(off))
    if base in pos:
        tau = tau + cross(q[..., base: base + 3] - point, F)
    return F, tau
