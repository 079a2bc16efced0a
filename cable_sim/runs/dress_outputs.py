"""A job's dress-pack outputs: the observers (bending, spans, route) and what they add to
the summary (``bending``, ``mounting``, ``springs``, ``guides``) and its warnings."""

from cable_sim.runs.bending import BendingRecorder, SpanRecorder
from cable_sim.runs.checks import (bend_warnings, min_bend_radius, robot_warnings,
                                   spring_warnings, taut_warnings, thickness)


def holds_by_chain(scene):
    """Chain -> its spans between holds, each ``[(name, s), (name, s)]``: consecutive clips
    (none ending at a guide), or an unrouted scene's held ends."""
    out = {}
    if scene.routed:
        # a span ending at a sliding guide gets its length from the slide (a retractor
        # keeps it straight by design): its slack is the spring's travel, checked there
        for chain in {c.chain for c in scene.clips}:
            on = sorted((c for c in scene.clips if c.chain == chain), key=lambda c: c.s)
            for a, b in zip(on, on[1:]):
                if a.mode not in ("sliding", "ring") and b.mode not in ("sliding", "ring"):
                    out.setdefault(chain, []).append([(a.name, a.s), (b.name, b.s)])
        return out
    else:
        ends = []  # the held ends of an unrouted scene
        if scene.has_robot:
            at = scene.attach
            if at.start_link:
                ends.append(("start", 0.0))
            if at.end_link:
                ends.append(("end", scene.cable.length))
        if len(ends) == 2:
            out[0] = [ends]
        for i, d in enumerate(scene.cables):
            if d.start_link and d.end_link:
                out[i + 1] = [[(f"cable{i + 1}_start", 0.0), (f"cable{i + 1}_end", d.length)]]
    return out


def dress_observers(scene, sim, points, rec):
    """The observers of the dress-pack outputs (also stored in ``rec`` by name)."""
    obs = []
    rec["bending"] = BendingRecorder(sim.cable, points)
    obs.append(rec["bending"])
    holds = holds_by_chain(scene)
    if holds:
        from cable_sim.mechanics.routing import ElementMaps   # routed and held scenes only
        rec["spans"] = SpanRecorder(sim.cable, ElementMaps(sim.cable), holds)
        obs.append(rec["spans"])
    if sim.route is not None:
        from cable_sim.runs.route_recorder import RouteRecorder
        rec["route"] = RouteRecorder(sim)
        obs.append(rec["route"])
    if sim.contact is not None:
        from cable_sim.runs.route_recorder import ContactRecorder
        tol = scene.contact.tolerance or 0.1 * thickness(scene)
        rec["contact"] = ContactRecorder(sim, tol)
        obs.append(rec["contact"])
    return obs


def dress_summary(scene, sim, rec, summary):
    """Add the dress-pack results and warnings to a job's summary."""
    bending = rec["bending"].summary(min_bend_radius(scene))
    summary["bending"] = bending
    warnings = summary.setdefault("warnings", [])
    warnings += bend_warnings(scene, bending)
    if "spans" in rec:
        spans = rec["spans"].peak
        summary["spans"] = {k: {"peak_ratio": r, "t": t} for k, (r, t) in spans.items()}
        warnings += taut_warnings(scene, spans)
    warnings += robot_warnings(scene, sim, summary.get("joint_reactions", {}))
    if "contact" in rec:
        c = summary["contact"] = rec["contact"].summary()
        if c["max_penetration_m"] > c["tolerance_m"]:
            warnings.append(f"the cable penetrates a contact shape by {c['max_penetration_m'] * 1000:.3g}"
                            f" mm (element {c['element']}, t = {c['t']:.4g} s), beyond the "
                            f"tolerance {c['tolerance_m'] * 1000:.3g} mm: raise contact.stiffness")
    if "route" in rec:
        summary["mounting"] = rec["route"].mounting
        summary.update(rec["route"].summary())
        warnings += spring_warnings(sim, summary["springs"])
