"""One job = one scene run with the observers its outputs need (the CLI, the batch runner
and the ROS node's look-ahead all call ``run_job``)."""

from dataclasses import dataclass

import numpy as np

from cable_sim.mechanics.strain import Point
from cable_sim.runs.estimate import run
from cable_sim.runs.frames import FrameRecorder
from cable_sim.runs.life import damage_columns, life_of, scene_points
from cable_sim.runs.observers import History, PointRecorder, ReactionRecorder
from cable_sim.runs.simulate import run_duration
from cable_sim.scene import SceneError


@dataclass
class JobResult:
    """What a job produced: the summary (JSON-able), history columns, recorders."""

    scene: object
    summary: dict
    columns: dict
    life: dict = None
    frames: FrameRecorder = None
    sim: object = None


def remap_points(points, n_from, n_to):
    """Points of a uniform n_from-element mesh at the same arc lengths on an n_to mesh."""
    if n_from == n_to:
        return list(points)
    out = []
    for p in points:
        s = (p.element + p.xi) / n_from * n_to
        e = min(int(s), n_to - 1)
        out.append(Point(p.name, e, s - e, p.y, p.z))
    return out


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
        obs = [PointRecorder(sim.cable, points, every_step=life)]
        rec["points"] = obs[0]
        if sim.robot is not None:
            obs.append(ReactionRecorder(sim))
            rec["reactions"] = obs[-1]
        if frames:
            n_out = max(1, int(run_duration(scene, sim) / scene.solver.dt
                               / scene.solver.output_every))
            obs.append(FrameRecorder(sim, points, scene.fatigue.quantity,
                                     stride=-(-n_out // max_frames)))
            rec["frames"] = obs[-1]
        rec["sim"] = sim
        return obs

    companion = {}

    def comp_setup(sim):
        # the same material points on the companion's mesh (mesh doubling refines it)
        companion["points"] = PointRecorder(sim.cable, remap_points(
            points, scene.cable.elements, sim.cable.n_elements), every_step=True)
        return [companion["points"]]

    def hook(csim, factor):
        main = life_of(scene, rec["sim"], rec["points"])
        comp = life_of(scene, csim, companion["points"])
        crit, m = main["critical_point"], main["methods"][0]
        a, b = main["life_repeats"][crit][m], comp["life_repeats"][crit][m]
        rel = abs(a - b) * factor / a if np.isfinite(a) and a > 0 else float("nan")
        return {"life_point": crit, "life_method": m, "life_rel": rel}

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
