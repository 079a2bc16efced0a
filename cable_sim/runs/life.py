"""From a scene's point histories to fatigue life in repeats of the motion cycle.

The scene's ``[fatigue]`` section gives the counted quantity, the life curve and the
material strengths for the mean-stress corrections; ``[[points]]`` adds points of interest
to the default set (``cable_sim.mechanics.strain``).  The counted history of every point is
scaled by ``fatigue.stress_factor`` (the map from the homogenised cable's stress to the
stress in the part the curve describes, e.g. a conductor wire), then counted:

* over the last repeat of the motion cycle, closed on itself (a repeating history's residue
  closes), when the trajectory repeats (``repeat > 1``) or ``fatigue.closed = true``;
* over the whole run, open (residue as half cycles), otherwise.

Damage per repeat (Palmgren-Miner) gives the life in repeats ``1 / D`` and the damage rate
``D / cycle_time`` per second of operation.
"""

import numpy as np

from cable_sim.fatigue.methods import material_parameters
from cable_sim.mechanics.strain import Point, default_points, locate
from cable_sim.scene import SceneError


def scene_points(scene):
    """The points of interest of a scene: the defaults (every element's ends and middle at
    four fibres, on every chain), then the scene's own ``[[points]]`` by arc length."""
    c = scene.cable
    chains = [(c.length, c.elements)] + [(d.length, d.elements) for d in scene.cables]
    section = scene.section_spec
    pts = []
    for p in scene.points:
        e, xi = locate(chains, p.chain, p.s)
        if p.angle is not None:
            y, z = section.surface_point(p.angle)
        elif p.y is None and p.z is None:
            y, z = section.surface_point(0.0)
        else:
            y, z = p.y or 0.0, p.z or 0.0
        pts.append(Point(p.name, e, xi, y, z))
    # the scene's own points first: they lead the table and win a tie for the critical one
    if scene.fatigue.default_points:
        pts += default_points(chains, section)
    if len({p.name for p in pts}) != len(pts):
        raise SceneError(f"{scene.path}: a [[points]] name repeats a default point's name")
    return pts


#: ``cable.strain_recovery = "auto"``: each element kind's best recovery (README, Method)
AUTO_RECOVERY = {"ancf3243": "midpoint", "ancf_cable": "reaction", "ancf3333": "reaction"}


def strain_recovery(scene):
    """How the points' strain is recovered (``cable.strain_recovery``): False (pointwise),
    ``"midpoint"`` or ``"reaction"`` (``cable_sim.mechanics.strain.PointEvaluator``)."""
    mode = scene.cable.strain_recovery
    if mode == "auto":
        return AUTO_RECOVERY[scene.cable.element]
    return False if mode == "pointwise" else mode


def make_curve(fat):
    """The life curve of a ``[fatigue]`` spec (validated at load)."""
    # the counting modules (and their compiled kernels) only where a life is counted: a
    # run without one (cable-sim run) never imports them
    from cable_sim.fatigue.sn import BasquinCurve, StrainLifeCurve
    if fat.curve == "basquin":
        kw = {}
        if fat.Sd > 0:
            kw["Sd"] = fat.Sd
            if fat.m2 > 0:
                kw["m2"] = fat.m2
        return BasquinCurve(fat.m, fat.Sc, fat.Nc, on=fat.on, **kw)
    return StrainLifeCurve(fat.E, fat.sigma_f, fat.b, fat.eps_f, fat.c)


def material(fat):
    """The strengths the spec's mean-stress methods need."""
    return material_parameters(fat, fat.methods)


def life_of(scene, sim, recorder):
    """The life table of a run from its point recorder (every step of the run)."""
    from cable_sim.fatigue.assessment import life_table
    traj = sim.trajectory
    repeating = traj is not None and traj.repeat > 1
    fat = scene.fatigue
    try:
        res = life_table(np.array(recorder.t), recorder.series(fat.quantity),
                         [p.name for p in recorder.points], make_curve(fat), fat.methods,
                         material(fat), stress_factor=fat.stress_factor,
                         hysteresis=fat.hysteresis,
                         cycle_time=traj.cycle_time if repeating else None,
                         # the last repeat of the motion, wherever the run ends
                         window_end=traj.duration if repeating else None, closed=fat.closed)
    except ValueError as exc:
        raise SceneError(f"{scene.path}: {exc}; simulate at least the trajectory's duration "
                         "(scene.duration = 0 does)") from None
    series = recorder.series(fat.quantity)
    cab = sim.cable
    res["points"] = [{"name": p.name, "chain": int(cab.element_chain[p.element]),
                      "s": float(cab.element_start[p.element]
                                 + p.xi * cab.element.lengths[p.element]),
                      "element": p.element + 1, "xi": p.xi, "y": p.y, "z": p.z,
                      "max": float(series[:, j].max()), "min": float(series[:, j].min())}
                     for j, p in enumerate(recorder.points)]
    return res


def damage_columns(scene, recorder):
    """``damage:<point>`` history columns: Miner damage since the start (first method)."""
    from cable_sim.fatigue.assessment import cumulative_damage
    fat = scene.fatigue
    dmg = cumulative_damage(recorder.series(fat.quantity), make_curve(fat), fat.methods[0],
                            material(fat), stress_factor=fat.stress_factor,
                            hysteresis=fat.hysteresis)
    return {f"damage:{p.name}": dmg[:, j] for j, p in enumerate(recorder.points)}


def format_table(result, quantity, summary=None, named=(), shown=5):
    """The paper's Table 3 layout: life in repeats, points as rows, methods as columns.

    The scene's own points (``named``) are all shown, then the ``shown`` default points of
    shortest life (the rest are in the JSON summary); with the run's ``summary``, the
    critical point's life in hours and years below.
    """
    methods = result["methods"]
    crit = result["critical_point"]
    life = result["life_repeats"]
    names = [p["name"] for p in result["points"]]
    own = [n for n in names if n in set(named)]
    rest = sorted((n for n in names if n not in set(named)),
                  key=lambda n: min(life[n][m] for m in methods))
    rows = own + [n for n in rest[:shown] if n not in own]
    if crit not in rows:
        rows.append(crit)
    lines = [f"Life in repeats of the motion cycle (counted: {quantity})",
             f"{'point':<22}" + "".join(f"{m:>14}" for m in methods)]
    for nm in rows:
        row = f"{nm + (' *' if nm == crit else ''):<22}"
        row += "".join(f"{life[nm][m]:>14.3e}" for m in methods)
        lines.append(row)
    hidden = len(names) - len(rows)
    if hidden > 0:
        lines.append(f"({hidden} more points of longer life: --json or --out summary.json)")
    lines.append(f"* shortest life: {crit}")
    if summary is not None and "life_hours" in summary:
        cyc, per_year = summary["cycle_time_s"], summary["operating_hours_per_year"]
        lines.append(f"  in operation ({cyc:g} s a cycle, fatigue.cycle_time; {per_year:g} h a "
                     "year, fatigue.hours_per_year):")
        for m in methods:
            h, y = summary["life_hours"][crit][m], summary["life_years"][crit][m]
            lines.append(f"  {m:<10} {result['life_repeats'][crit][m]:.3e} repeats = "
                         f"{h:.4g} h = {y:.3g} years")
    return "\n".join(lines)
