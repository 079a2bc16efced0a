"""Whether a scene twists its cable about its own axis, for elements that cannot.

An element without a twist coordinate (``ancf_cable``: nodes carry ``r`` and ``r_x`` only)
has clamps and brackets that hold the tangent's direction and leave the section free to
swivel about it.  A holder that turns about the cable's axis (a spinning clamp, a wrist
joint whose axis runs along the cable at the flange) would twist a real cable; this model
would not follow.  So a scene is refused when a holder's rotation about the cable's tangent
there, relative to the chain's other holders (or absolute, for a chain held once), exceeds
``TWIST_LIMIT`` at any of the sampled times.

The twist of a holder is ``phi(t) = int_0^t w . t_h dt``: its frame's angular velocity
``w`` (world) along the tangent ``t_h`` it holds (fixed in the frame, world at time t).
"""

import numpy as np

from cable_sim.mechanics.constraints.bracket import FrameBracket
from cable_sim.mechanics.constraints.clamp import NodeClamp
from cable_sim.scene import SceneError

#: Largest relative turn of two holders about the cable's axis a torsion-free element may
#: ignore, rad: 0.1 rad over a 0.3 m cable of the paper's section is a shear stress of
#: 7e5 Pa, 4 % of its bending stress (G J phi / L).
TWIST_LIMIT = 0.1

#: Times sampled over the run.
SAMPLES = 400


def holders(sim):
    """``(name, chain, node, frame)`` of every constraint that holds a node's tangent to a
    prescribed frame."""
    cab = sim.cable
    out = []
    for c in sim.model.constraints:
        if isinstance(c, NodeClamp) and c.mode != "position":
            frame = c.frame
        elif isinstance(c, FrameBracket):
            frame = c.anchor.frame
        else:
            continue
        node = c.role.node // cab.coords_per_node
        chain = next(i for i, (first, count) in enumerate(cab.chains)
                     if first <= node < first + count)
        out.append((c.name, chain, node, frame))
    return out


def twist_angles(sim, duration, samples=SAMPLES):
    """Times (T,) and each holder's twist ``phi`` (T,) about the tangent it holds, rad."""
    cab, q0 = sim.cable, sim.model.q0
    t = np.linspace(0.0, duration, samples)
    out = []
    for name, chain, node, frame in holders(sim):
        off = cab.vector_offset(cab.coords_per_node * node, "r_x")
        tan = q0[off: off + 3] / np.linalg.norm(q0[off: off + 3])
        local = frame.state(0.0).R.T @ tan
        if hasattr(frame, "angular_many"):  # a robot link or a rotating clamp: batched
            R, w = frame.angular_many(t)
            rate = np.einsum("ti,ti->t", w, R @ local)
        else:
            rate = np.array([float(st.w @ (st.R @ local)) for st in map(frame.state, t)])
        phi = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
        out.append((name, chain, phi))
    return t, out


def check_twist(scene, sim, duration):
    """Raise a SceneError naming the holders when a torsion-free element would have to
    twist (module docstring); nothing for elements with a twist coordinate."""
    if sim.cable.element.torsion or duration <= 0:
        return
    t, found = twist_angles(sim, duration)
    for chain in sorted({c for _, c, _ in found}):
        held = [(n, phi) for n, c, phi in found if c == chain]
        pairs = ([(held[0], None)] if len(held) == 1 else
                 [(held[i], held[i + 1]) for i in range(len(held) - 1)])
        for (a, pa), b in pairs:
            rel = pa if b is None else pa - b[1]
            k = int(np.argmax(np.abs(rel)))
            if abs(rel[k]) > TWIST_LIMIT:
                where = a if b is None else f"{a} and {b[0]}"
                raise SceneError(
                    f"{scene.path}: the cable would turn {np.degrees(abs(rel[k])):.0f} deg about "
                    f"its own axis at {where} (t = {t[k]:.3g} s): cable.element = "
                    f"'{scene.cable.element}' has no twist coordinate (its clamps and brackets "
                    "hold the tangent and let the section swivel), so it would not follow; use "
                    "cable.element = 'ancf3333' for this scene")
