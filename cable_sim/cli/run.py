"""``cable-sim run`` and ``cable-sim life``."""

import tempfile
from pathlib import Path

from cable_sim.cli.common import scene_and_samples, write_outputs
from cable_sim.io.jsonio import dumps


def print_summary(summary):
    """Readable summary of a run."""
    tip = summary["tip_position_m"]
    err = summary["error_estimate"]
    print(f"scene            {summary['scene']} ({summary['kind']})")
    print(f"run time         {summary['run_time_s']:.3f} s for {summary['simulated_time_s']:g} s "
          f"simulated, {summary['steps']} steps, {summary['newton_iterations']} Newton iterations")
    print(f"tip position     [{tip[0]:.6g}, {tip[1]:.6g}, {tip[2]:.6g}] m (world)")
    if "tip_position_norm_m" in err:
        extra = ""
        if "life_rel" in err:
            extra = f"; life at {err['life_point']} ~{100 * err['life_rel']:.2g} %"
        print(f"error estimate   {err['tip_position_norm_m']:.3g} m{extra} ({err['method']}, "
              f"companion {err['companion_run_time_s']:.3f} s)")
    else:
        print(f"error estimate   {err.get('error', err['method'])}")
    print(f"max |phi|        {summary['max_constraint_violation']:.3g}")
    for jn, r in summary.get("joint_reactions", {}).items():
        d = f", drive {r['peak_drive_torque']:.4g}" if "peak_drive_torque" in r else ""
        print(f"joint {jn:<10} peak force {r['peak_force_N']:.4g} N, torque "
              f"{r['peak_torque_Nm']:.4g} N m{d}")


def _job(args, life):
    from cable_sim.runs.job import run_job
    scene, samples = scene_and_samples(args)
    want_frames = args.out is not None or getattr(args, "rerun", None) is not None
    return run_job(scene, life=life, trajectory_samples=samples, frames=want_frames,
                   progress=not (args.quiet or args.json))


def cmd_run(args):
    """``cable-sim run``."""
    job = _job(args, life=False)
    if args.out:
        write_outputs(args.out, job.summary, job.columns, job.frames)
    if args.json:
        print(dumps(job.summary))
    else:
        print_summary(job.summary)
    return 0


def cmd_life(args):
    """``cable-sim life``."""
    from cable_sim.runs.life import format_table
    job = _job(args, life=True)
    summary, columns = job.summary, job.columns
    if args.out:
        write_outputs(args.out, summary, columns, job.frames)
    if args.rerun:
        from viz.convert import write_rrd_from_run
        if args.out:
            write_rrd_from_run(args.out, args.rerun)
        else:
            with tempfile.TemporaryDirectory() as tmp:
                write_outputs(Path(tmp), summary, columns, job.frames)
                write_rrd_from_run(Path(tmp), args.rerun)
    if args.json:
        print(dumps(summary))
    else:
        print_summary(summary)
        print()
        print(format_table(job.life, job.scene.fatigue.quantity,
                           named=[p.name for p in job.scene.points]))
    return 0
