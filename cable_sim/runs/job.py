"""One job = one scene run with the observers its outputs need (the CLI, the batch runner
and the ROS node's look-ahead all call ``run_job``)."""

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cable_sim.mechanics.trajectory import describe
from cable_sim.io.text import percent
from cable_sim.runs.estimate import order, run
from cable_sim.runs.life import damage_columns, life_of, scene_points, strain_recovery
from cable_sim.runs.observers import History, PointRecorder, ReactionRecorder
from cable_sim.runs.simulate import run_duration
from cable_sim.runs.dress_outputs import dress_observers, dress_summary
from cable_sim.scene import SceneError
from cable_sim.scene.sections import MAX_ELEMENTS


#: Points whose life (in the run or its companion) is this many times the critical life or
#: longer do not enter the life's error estimate: no refinement makes them critical.
RELEVANT_LIFE_RATIO = 1e3


def life_change(main, comp, factor):
    """The life's error estimate from a companion run: the worst relative change (times the
    Richardson ``factor``) over every point of both runs whose life is within
    ``RELEVANT_LIFE_RATIO`` of the critical life, with that point's name (``life_rel``); and
    the critical life's own (``critical_life_rel``: the run's shortest life against the
    companion's shortest, wherever each lies)."""
    m = main["methods"][0]
    lives = main["life_repeats"]
    crit = main["critical_point"]
    crit_life = lives[crit][m]
    worst, where = 0.0, crit
    for name, by_method in lives.items():
        if name not in comp["life_repeats"]:
            continue
        a, b = by_method[m], comp["life_repeats"][name][m]
        if not (np.isfinite(a) and a > 0) and a != b:
            continue
        if min(a, b) > RELEVANT_LIFE_RATIO * crit_life:
            continue
        rel = relative_difference(a, b, factor)
        if rel > worst:
            worst, where = rel, name
    out = {"life_point": where, "life_method": m, "life_rel": worst, "critical_point": crit}
    # The answer is the shortest life over the points, not one point's: near a peak of
    # curvature the critical point moves with the mesh (paper scene, 16 elements: the worst
    # point's own life 4 % from converged, the critical life 2 %).
    comp_lives = [v[m] for v in comp["life_repeats"].values()]
    if comp_lives:
        out["critical_life_rel"] = relative_difference(crit_life, min(comp_lives), factor)
    return out


def reaction_change(main, comp, factor):
    """The reactions' error estimate: the worst relative change of a peak reaction force
    over the joints (times ``factor``), with the joint's name."""
    worst, where = 0.0, None
    for joint, r in main.items():
        a, b = r["peak_force_N"], comp.get(joint, {}).get("peak_force_N", float("nan"))
        if a > 0 and np.isfinite(b):
            rel = abs(a - b) * factor / a
            if rel > worst:
                worst, where = rel, joint
    return {"reaction_joint": where, "reaction_rel": worst}


def error_warnings(scene, est):
    """The warning when the run's error estimate (the life's, else the reactions') is above
    ``solver.max_error``, naming the mesh the estimate's ``h^p`` model says would meet it."""
    limit = scene.solver.max_error
    if est.get("life_rel") is not None:
        e, what = est["life_rel"], f"life at {est['life_point']}"
    elif est.get("reaction_rel") is not None and est.get("reaction_joint"):
        e, what = est["reaction_rel"], f"peak force of {est['reaction_joint']}"
    else:
        return []
    if not e > limit:
        return []
    n, p = scene.cable.elements, order(scene)
    head = (f"the error estimate of the {what} ({percent(e)}) is above solver.max_error = "
            f"{100 * limit:g} %")
    if not np.isfinite(e):
        return [f"{head}: refine the mesh (cable-sim study shows how far)"]
    # 25 % margin on the model's count: the estimate itself is only good to a factor ~2
    need = int(min(np.ceil(1.25 * n * (e / limit) ** (1.0 / p)), MAX_ELEMENTS))
    return [f"{head}: about cable.elements = {need} would meet it (from the estimate's "
            f"h^{p} model; cable-sim study checks it)"]


class LazyColumns(Mapping):
    """History columns whose last ones (``more()``: the points' quantities, and a life's
    ``counted:`` and ``damage:<point>`` columns, a fifth of a paper-scene life's time) are
    computed on first read: only written outputs (and a study's strains) read them."""

    def __init__(self, columns, more):
        self._columns, self._more = dict(columns), more

    def _all(self):
        if self._more is not None:
            self._columns.update(self._more())
            self._more = None
        return self._columns

    def __getitem__(self, name):
        return self._all()[name]

    def __iter__(self):
        return iter(self._all())

    def __len__(self):
        return len(self._all())


@dataclass
class JobResult:
    """What a job produced: the summary (JSON-able), history columns, recorders."""

    scene: object
    summary: dict
    columns: Mapping
    life: dict = None
    frames: object = None           # runs.frames.FrameRecorder
    sim: object = None
    #: the counted window (start, end) of the life, s
    window: tuple = None


def relative_source(source):
    """A trajectory's source for messages, paths relative to the current folder."""
    from cable_sim.scene.load import relative_to_cwd
    head, sep, rest = source.partition(" ")
    return relative_to_cwd(head) + sep + rest if head.startswith("/") else source


def relative_difference(a, b, factor):
    """``|a - b| factor / |a|`` of a main run's value ``a`` and its companion's ``b``: 0
    when they agree (also two infinite or two zero lives), inf when only one is zero or
    infinite."""
    if a == b:
        return 0.0
    if not (np.isfinite(a) and np.isfinite(b)) or a == 0:
        return float("inf")
    return abs(a - b) * factor / abs(a)


def reactions_rel(main, comp, factor):
    """Relative error estimate of every joint's peak force, torque and drive torque."""
    out = {}
    for jn, r in main.items():
        c = comp.get(jn, {})
        out[jn] = {k.split("_")[1] if k != "peak_drive_torque" else "drive":
                   relative_difference(v, c[k], factor) for k, v in r.items() if k in c}
    return out


def tip_held(scene):
    """True when the cable's free end (the tip) is attached to something: its error
    estimate then says nothing about the run (it is zero by construction)."""
    last = len(scene.cables) - 1 if scene.cables else 0
    length = scene.cables[-1].length if scene.cables else scene.cable.length
    if any(c.chain == last and c.mode in ("fixed", "pinned", "swivel")
           and abs(c.s - length) <= 1e-9 * length for c in scene.clips):
        return True          # a routed cable's end clip (a bracket at s = its length)
    if scene.cables:
        return bool(scene.cables[-1].end_link)
    return scene.has_robot and bool(scene.attach.end_link)


def run_job(scene, life=True, trajectory_samples=None, frames=False, progress=False,
            max_frames=4000):
    """Run a validated scene; with ``life`` add the fatigue results to the summary.

    ``run_time_s`` is the job's wall time (the run, its error-estimate companions and the
    life), ``solve_time_s`` the run's alone.
    The summary holds the keys of ``cable_sim.runs.simulate``, ``joint_reactions`` for
    robot scenes and, with ``life``: ``points``, ``life_repeats``, ``damage_per_repeat``,
    ``damage_rate_per_s``, ``critical_point``, ``cycle_time_s``, ``counted``; the error
    estimate then also gives the critical point's relative life error.
    """
    t_start = time.perf_counter()
    if life and not scene.dynamic:
        raise SceneError(f"{scene.path}: a static scene has no load cycles to count: a life "
                         "needs a dynamic scene (e.g. scenes/cantilever_swing.toml); use "
                         "cable-sim run for its strains")
    if life and not scene.fatigue_given:
        raise SceneError(f"{scene.path}: has no [fatigue] section: a life needs the cable's "
                         "S-N curve (fatigue.m, fatigue.Sc, fatigue.Nc) and, for mean-stress "
                         "corrections, fatigue.Su; add the section (docs/scene_keys.md)")
    points = scene_points(scene)
    hist = History()
    rec = {}

    def setup(sim):
        # the counted history at every step: output thinning must not thin the count
        obs = [PointRecorder(sim.cable, points, every_step=life,
                             recovery=strain_recovery(scene), model=sim.model)]
        rec["points"] = obs[0]
        if sim.robot is not None or sim.route is not None:
            obs.append(ReactionRecorder(sim))
            rec["reactions"] = obs[-1]
        obs += dress_observers(scene, sim, points, rec)
        if frames:
            from cable_sim.runs.frames import FrameRecorder   # only for written outputs
            n_out = max(1, int(run_duration(scene, sim) / scene.solver.dt
                               / scene.solver.output_every))
            obs.append(FrameRecorder(sim, points, scene.fatigue.quantity,
                                     stride=-(-n_out // max_frames),
                                     recovery=strain_recovery(scene)))
            rec["frames"] = obs[-1]
        rec["sim"] = sim
        return obs

    companion = {}

    def comp_setup(sim):
        obs = []
        if life:
            # the same points (by arc length) on the companion's mesh (mesh doubling refines it)
            companion["points"] = PointRecorder(sim.cable, scene_points(sim.scene),
                                                every_step=True,
                                                recovery=strain_recovery(sim.scene),
                                                model=sim.model)
            obs.append(companion["points"])
        if sim.robot is not None:
            companion["reactions"] = ReactionRecorder(sim)
            obs.append(companion["reactions"])
        return obs

    def hook(csim, factor):
        out = {}
        if "reactions" in companion:
            main_r, comp_r = rec["reactions"].summary(), companion["reactions"].summary()
            out["reactions_rel"] = reactions_rel(main_r, comp_r, factor)
            out.update(reaction_change(main_r, comp_r, factor))
        if life:
            out.update(life_change(life_of(scene, rec["sim"], rec["points"]),
                                   life_of(csim.scene, csim, companion["points"]), factor))
        return out

    summary, sim, _ = run(scene, [hist], progress=progress, trajectory_samples=trajectory_samples,
                          setup=setup, companion_setup=comp_setup, companion_hook=hook)
    summary["error_estimate"]["tip_held"] = tip_held(scene)
    summary["warnings"] = summary.get("warnings", []) + error_warnings(scene,
                                                                       summary["error_estimate"])
    if "reactions" in rec:
        summary["joint_reactions"] = rec["reactions"].summary()
    dress_summary(scene, sim, rec, summary)
    if sim.trajectory is not None and hasattr(sim.trajectory, "cycle_time"):
        tr = sim.trajectory
        source = getattr(tr, "source", "trajectory")
        summary["trajectory"] = {"source": source, "samples": len(tr.t),
                                 "interpolation": tr.interpolation, "repeat": tr.repeat,
                                 "cycle_time_s": tr.cycle_time,
                                 "text": describe(tr, relative_source(source))}
    columns = hist.columns()
    for k in ("bending", "reactions", "route", "contact"):
        if k in rec:
            columns.update(rec[k].columns())
    pr = rec["points"]
    # history.csv keeps the output stride; a life's count used every step
    keep = np.searchsorted(np.array(pr.t), np.array(hist.t)) if life else None

    def point_columns():
        # every quantity at every point (and a life's counted and damage histories): only
        # written outputs read them, and at 200 elements they are 0.6 s of copying
        out = pr.columns() if keep is None else {k: v[keep] for k, v in pr.columns().items()}
        if life:
            fat = scene.fatigue
            series = pr.series(fat.quantity)[keep] * fat.stress_factor
            out.update({f"counted:{p.name}": series[:, j] for j, p in enumerate(pr.points)})
            out.update({k: v[keep] for k, v in damage_columns(scene, pr).items()})
        return out

    result = JobResult(scene, summary, LazyColumns(columns, point_columns),
                       frames=rec.get("frames"), sim=sim)
    if life:
        res = life_of(scene, sim, pr)
        traj = sim.trajectory
        cycle = scene.fatigue.cycle_time or (traj.cycle_time if traj is not None
                                             else res["window_s"])
        hours = {p: {m: v * cycle / 3600.0 for m, v in lives.items()}
                 for p, lives in res["life_repeats"].items()}
        per_year = scene.fatigue.hours_per_year
        summary.update(points=res["points"], life_repeats=res["life_repeats"],
                       life_hours=hours,
                       life_years={p: {m: v / per_year for m, v in h.items()}
                                   for p, h in hours.items()},
                       operating_hours_per_year=per_year,
                       damage_per_repeat=res["damage_per_repeat"],
                       damage_rate_per_s=res["damage_rate_per_s"],
                       critical_point=res["critical_point"], cycle_time_s=cycle,
                       counted=scene.fatigue.quantity, counted_closed=res["counted_closed"])
        result.life = res
        end = traj.duration if traj is not None and traj.repeat > 1 else float(pr.t[-1])
        result.window = (end - res["window_s"], end)
    summary["run_time_s"] = time.perf_counter() - t_start
    return result


def _reaction_unit(rest):
    comp = rest.rpartition(":")[2]                  # fx ... tz
    unit, what = ("N", "force") if comp[0] == "f" else ("N m", "torque")
    return (f"{unit}, the {comp[1]} component of the {what} of the joint's reaction, in the "
            "joint's frame (robot joints: the child link's; clamps and brackets: the holding "
            "link's; clips and guides: the hold's tangent, width, height)")


#: ``history.csv`` column families of the dress-pack recorders -> their unit and meaning.
DRESS_UNITS = {
    "curvature": lambda st: "1/m, the centre line's curvature at the station (bend radius "
                            "= 1 / curvature)",
    "torsion": lambda st: "rad/m, the section frame's twist rate about the tangent (0: an "
                          "element without a twist coordinate)",
    "reaction": _reaction_unit,
    "spring": lambda rest: ("N, the spring's tension" if rest.endswith(":force")
                            else "m, the spring's length"),
    "guide": lambda rest: "m, the arc length of the cable at the guide",
    "contact": lambda rest: ("m, the deepest point's penetration (negative: the clearance)"
                             if rest == "penetration" else
                             f"N, the force of {rest}'s contact shapes on the cable (magnitude)"),
}


def history_units(result):
    """``history.json``: every ``history.csv`` column's unit and meaning, and how the
    life is counted from the ``counted:<point>`` columns (a command that reproduces it)."""
    from cable_sim.mechanics.strain import QUANTITIES
    scene = result.scene
    cols = {"t": "s, simulated time (the installed state at 0; the start-up cycle included)"}
    for c in ("tip_x", "tip_y", "tip_z"):
        cols[c] = f"m, {c[-1]} of the cable's free end, world frame"
    fat = scene.fatigue
    for name in result.columns:
        q, _, point = name.partition(":")
        if q in QUANTITIES:
            cols[name] = QUANTITIES[q] + (" (the cable's, before fatigue.stress_factor)"
                                          if q != "axial_strain" else "")
        elif q == "counted":
            unit = "1" if fat.quantity == "axial_strain" else "Pa"
            cols[name] = (f"{unit}, what the life counts: {fat.quantity} x stress_factor "
                          f"{fat.stress_factor:g}")
        elif q == "damage":
            cols[name] = (f"1, Miner damage since t = 0 ({fat.methods[0]}, residue as half "
                          "cycles)")
        elif q in DRESS_UNITS:
            cols[name] = DRESS_UNITS[q](point)
    out = {"columns": cols, "rows": "every solver.output_every-th step "
           f"({scene.solver.output_every}); the life counts every step"}
    if result.life is not None:
        a, b = result.window
        closed = result.life["counted_closed"]
        crit = result.life["critical_point"]
        out["life"] = {
            "counted_from_s": a, "counted_to_s": b, "closed": closed,
            "how": ("the life is the rainflow count of counted:<point> between "
                    "counted_from_s and counted_to_s" + (", closed on itself (one repeat)"
                                                          if closed else ", open")),
            "reproduce": (f"cable-sim fatigue history.csv --column counted:{crit} --scene "
                          f"{scene.path} --scale 1 --start {a:.10g} --end {b:.10g}"
                          + (" --repeating" if closed else "")
                          + (" (exact with solver.output_every = 1)"
                             if scene.solver.output_every > 1 else "")),
        }
    return out
