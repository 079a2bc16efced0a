"""``cable-sim run`` and ``cable-sim life``."""

import tempfile
import time
from pathlib import Path

from cable_sim.io.text import percent
from cable_sim.cli.common import scene_and_samples
from cable_sim.cli.outputs import OutputFolder, check_writable_file, result_files
from cable_sim.io.jsonio import dumps


def print_summary(summary):
    """Readable summary of a run."""
    tip = summary["tip_position_m"]
    err = summary["error_estimate"]
    print(f"scene            {summary['scene']} ({summary['kind']})")
    comp = err.get("companion_run_time_s")
    parts = f"the run {summary['solve_time_s']:.2f} s" + (
        f", error estimate {comp:.2f} s" if comp is not None else "")
    written = (f"; the outputs written in {summary['write_time_s']:.2f} s more"
               if "write_time_s" in summary else "")
    print(f"run time         {summary['run_time_s']:.2f} s for the command ({parts}){written}; "
          f"{summary['simulated_time_s']:g} s simulated, {summary['steps']} steps, "
          f"{summary['newton_iterations']} Newton iterations")
    if "trajectory" in summary:
        print(f"trajectory       {summary['trajectory']['text']}")
    print(f"tip position     [{tip[0]:.6g}, {tip[1]:.6g}, {tip[2]:.6g}] m (world)")
    print(f"error estimate   {format_estimate(err)}")
    print(f"max |phi|        {summary['max_constraint_violation']:.3g}")
    print(f"peak strain      {summary['peak_strain']['value']:.3g} at "
          f"{summary['peak_strain']['point']} (t = {summary['peak_strain']['t']:.4g} s; "
          f"limit solver.max_strain = {summary['peak_strain']['limit']:g})")
    for n in summary.get("notices", []):
        print(f"notice           {n}")
    b = summary.get("bending")
    if b:
        tors = (f"; torsion up to {b['max_torsion_rad_per_m']:.3g} rad/m at {b['torsion_at']}"
                if b["torsion_modelled"] else "; no torsion (the element has no twist)")
        print(f"bend radius      {b['min_bend_radius_m'] * 1000:.4g} mm at {b['at']} (t = "
              f"{b['t']:.4g} s; limit {b['min_bend_radius_limit_m'] * 1000:.4g} mm){tors}")
    m = summary.get("mounting")
    if m:
        holds = ", ".join(f"{k} {v['force_N']:.3g} N {v['torque_Nm']:.3g} N m"
                          for k, v in m["holds"].items())
        print(f"mounted          strain energy {m['strain_energy_J']:.3g} J; holds: {holds}")
    for name, sp in summary.get("springs", {}).items():
        print(f"spring {name:<9} force {sp['min_force_N']:.4g} to {sp['peak_force_N']:.4g} N, "
              f"length {sp['min_length_m']:.4g} to {sp['max_length_m']:.4g} m")
    for name, g in summary.get("guides", {}).items():
        print(f"guide {name:<10} the cable slides {g['travel_m'] * 1000:.3g} mm (s from "
              f"{g['min_s_m']:.4g} to {g['max_s_m']:.4g} m)")
    c = summary.get("contact")
    if c:
        forces = ", ".join(f"{k} {v:.3g} N" for k, v in c["peak_force_N"].items() if v > 0)
        print(f"contact          deepest {c['max_penetration_m'] * 1000:.3g} mm (tolerance "
              f"{c['tolerance_m'] * 1000:.3g} mm); peak forces: {forces or 'none'}")
    for w in summary.get("warnings", []):
        print(f"warning          {w}")
    for jn, r in summary.get("joint_reactions", {}).items():
        d = f", drive {r['peak_drive_torque']:.4g}" if "peak_drive_torque" in r else ""
        e = ""
        if "drive" in err.get("reactions_rel", {}).get(jn, {}):
            e = f" ({percent(err['reactions_rel'][jn]['drive'])})"
        print(f"joint {jn:<10} peak force {r['peak_force_N']:.4g} N, torque "
              f"{r['peak_torque_Nm']:.4g} N m{d}{e}")


def format_estimate(err):
    """One line of the error estimate: of what the scene is about (life, reactions, a
    free tip), never a held tip's zero."""
    if "error" in err:
        return err["error"]
    if err["method"] == "none":
        return "none (solver.error_estimate = none)"
    parts = []
    if err.get("critical_life_rel") is not None:
        parts.append(f"critical life {percent(err['critical_life_rel'])}")
    if err.get("life_rel") is not None:
        parts.append(f"worst point {err['life_point']} {percent(err['life_rel'])}")
    rr = [(jn, v["drive"]) for jn, v in err.get("reactions_rel", {}).items() if "drive" in v]
    if rr:
        jn, v = max(rr, key=lambda x: x[1])
        parts.append(f"drive torque of {jn} {percent(v)}")
    if not err.get("tip_held", False):
        parts.append(f"tip {err['tip_position_norm_m']:.3g} m")
    if not parts:
        parts.append("the tip is held (no free quantity to estimate)")
    return f"{'; '.join(parts)} ({err['method']}, companion {err['companion_run_time_s']:.3f} s)"


def _job(args, life):
    from cable_sim import STARTED
    from cable_sim.runs.job import run_job
    scene, samples = scene_and_samples(args)
    want_frames = args.out is not None or getattr(args, "rerun", None) is not None
    job = run_job(scene, life=life, trajectory_samples=samples, frames=want_frames,
                  progress=not (args.quiet or args.json))
    # what the user waited for: the whole command, imports and scene loading included
    job.summary["run_time_s"] = time.perf_counter() - STARTED
    return job


def _files(job):
    from cable_sim.runs.job import history_units
    return result_files(job.summary, job.columns, history_units(job), job.frames)


def _write(out, job):
    """Write the run's files; their time goes to ``write_time_s`` (printed and in the JSON
    on stdout: ``summary.json`` is written before it is known)."""
    t0 = time.perf_counter()
    out.commit(_files(job))
    job.summary["write_time_s"] = time.perf_counter() - t0


def cmd_run(args):
    """``cable-sim run``."""
    with OutputFolder(args.out) as out:
        job = _job(args, life=False)
        if args.out is not None:  # the files (and the damage history) only when written
            _write(out, job)
    if args.json:
        print(dumps(job.summary))
    else:
        print_summary(job.summary)
    return 0


def cmd_life(args):
    """``cable-sim life``."""
    from cable_sim.runs.life import format_table
    if args.rerun:
        check_writable_file(args.rerun, "--rerun")
    with OutputFolder(args.out) as out:
        job = _job(args, life=True)
        if args.out is not None:  # the files (and the damage history) only when written
            _write(out, job)
    if args.rerun:
        from viz.convert import write_rrd_from_run
        if args.out:
            write_rrd_from_run(args.out, args.rerun)
        else:
            with tempfile.TemporaryDirectory() as tmp:
                OutputFolder(tmp).commit(_files(job))
                write_rrd_from_run(Path(tmp), args.rerun)
    if args.json:
        print(dumps(job.summary))
    else:
        print_summary(job.summary)
        print()
        print(format_table(job.life, job.scene.fatigue.quantity, job.summary,
                           named=[p.name for p in job.scene.points]))
    return 0
