"""One job = one scene run with the observers its outputs need (the CLI, the batch runner
and the ROS node's look-ahead all call ``run_job``)."""

from dataclasses import dataclass

import numpy as np

from cable_sim.runs.estimate import run
from cable_sim.runs.frames import FrameRecorder
from cable_sim.runs.life import damage_columns, life_of, scene_points, strain_recovery
from cable_sim.runs.observers import History, PointRecorder, ReactionRecorder
from cable_sim.runs.simulate import run_duration
from cable_sim.scene import SceneError


#: Points whose life (in the run or its companion) is this many times the critical life or
#: longer do not enter the life's error estimate: no refinement makes them critical.
RELEVANT_LIFE_RATIO = 1e3


def life_change(main, comp, factor):
    """The life's error estimate from a companion run: the worst relative change (times the
    Richardson ``factor``) over every point whose life is within ``RELEVANT_LIFE_RATIO`` of
    the critical life, with that point's name; and the critical point's own."""
    m = main["methods"][0]
    lives = main["life_repeats"]
    crit = main["critical_point"]
    crit_life = lives[crit][m]
    worst, where = 0.0, crit
    for name, by_method in lives.items():
        a, b = by_method[m], comp["life_repeats"][name][m]
        if not (np.isfinite(a) and a > 0):
            continue
        if min(a, b) > RELEVANT_LIFE_RATIO * crit_life:
            continue
        rel = abs(a - b) * factor / a if np.isfinite(b) else float("inf")
        if rel > worst:
            worst, where = rel, name
    a, b = crit_life, comp["life_repeats"][crit][m]
    crit_rel = (abs(a - b) * factor / a if np.isfinite(a) and a > 0 and np.isfinite(b)
                else float("nan"))
    return {"life_point": where, "life_method": m, "life_rel": worst,
            "critical_point": crit, "critical_life_rel": crit_rel}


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


@dataclass
class JobResult:
    """What a job produced: the summary (JSON-able), history columns, recorders."""

    scene: object
    summary: dict
    columns: dict
    life: dict = None
    frames: FrameRecorder = None
    sim: object = None


def run_job(scene, life=True, trajectory_samples=None, frames=False, progress=False,
            max_frames=4000):
    """Run a validated scene; with ``life`` add the fatigue results to the summary.

    The summary holds the keys of ``cable_sim.runs.simulate``, ``joint_reactions`` for
    robot scenes and, with ``life``: ``points``, ``life_repeats``, ``damage_per_repeat``,
    ``damage_rate_per_s``, ``critical_point``, ``cycle_time_s``, ``counted``; the error
    estimate then also gives the critical point's relative life error.
    """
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
        if sim.robot is not None:
            obs.append(ReactionRecorder(sim))
            rec["reactions"] = obs[-1]
        if frames:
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
        # the same points (by arc length) on the companion's mesh (mesh doubling refines it)
        companion["points"] = PointRecorder(sim.cable, scene_points(sim.scene),
                                            every_step=True,
                                            recovery=strain_recovery(sim.scene),
                                            model=sim.model)
        obs = [companion["points"]]
        if sim.robot is not None:
            companion["reactions"] = ReactionRecorder(sim)
            obs.append(companion["reactions"])
        return obs

    def hook(csim, factor):
        out = life_change(life_of(scene, rec["sim"], rec["points"]),
                          life_of(csim.scene, csim, companion["points"]), factor)
        if "reactions" in rec and "reactions" in companion:
            out.update(reaction_change(rec["reactions"].summary(),
                                       companion["reactions"].summary(), factor))
        return out

    summary, sim, _ = run(scene, [hist], progress=progress, trajectory_samples=trajectory_samples,
                          setup=setup, companion_setup=comp_setup if life else None,
                          companion_hook=hook if life else None)
    if "reactions" in rec:
        summary["joint_reactions"] = rec["reactions"].summary()
    columns = hist.columns()
    pr = rec["points"]
    if life:
        # history.csv keeps the output stride; the count used every step
        keep = np.searchsorted(np.array(pr.t), np.array(hist.t))
        columns.update({k: v[keep] for k, v in pr.columns().items()})
    else:
        columns.update(pr.columns())
    result = JobResult(scene, summary, columns, frames=rec.get("frames"), sim=sim)
    if life:
        res = life_of(scene, sim, pr)
        traj = sim.trajectory
        summary.update(points=res["points"], life_repeats=res["life_repeats"],
                       damage_per_repeat=res["damage_per_repeat"],
                       damage_rate_per_s=res["damage_rate_per_s"],
                       critical_point=res["critical_point"],
                       cycle_time_s=(traj.cycle_time if traj is not None else res["window_s"]),
                       counted=scene.fatigue.quantity, counted_closed=res["counted_closed"])
        result.life = res
        columns.update({k: v[keep] for k, v in damage_columns(scene, pr).items()})
    return result
