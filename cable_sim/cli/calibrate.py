"""``cable-sim calibrate``: fit cable parameters to a measured clamped-cable test."""

from pathlib import Path

from cable_sim.io.jsonio import dumps
from cable_sim.io.tables import read_measured
from cable_sim.scene import load_scene


def add_calibrate_args(p):
    """The arguments of ``cable-sim calibrate``."""
    p.add_argument("scene", help="scene describing the test (clamp, section, release)")
    p.add_argument("measured", help="CSV: t, then <name>@<arc length>:<x|y|z> displacement "
                   "columns (m)")
    p.add_argument("--fit", default="youngs_modulus,damping",
                   help="comma-separated scene keys to fit (cable.* may be written bare; "
                   "default %(default)s)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (repeatable)")
    p.add_argument("--max-sims", type=int, default=400,
                   help="simulation budget of the fit (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--out", help="write fit.png, fit.json and fitted.toml here")


def _fragment_toml(rep):
    by_sec = {}
    for k, f in rep["fitted"].items():
        sec, name = k.split(".", 1)
        by_sec.setdefault(sec, []).append(f"{name} = {f['value']:.6g}")
    return "\n".join(f"[{sec}]\n" + "\n".join(v) for sec, v in by_sec.items())


def cmd_calibrate(args):
    """``cable-sim calibrate``; exit status 4 when the fit does not converge."""
    from cable_sim.runs import calibrate as cal
    scene = load_scene(args.scene, args.overrides)
    keys = [k.strip() for k in args.fit.split(",") if k.strip()]
    meas = read_measured(args.measured, scene.cable.length, min_samples=len(keys) + 3)
    rep = cal.calibrate(scene, meas, keys, max_sims=args.max_sims,
                        progress=not (args.quiet or args.json))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        cal.plot_fit(out / "fit.png", scene, meas, rep)
        (out / "fit.json").write_text(dumps(rep, indent=2) + "\n")
        (out / "fitted.toml").write_text("# fitted by cable-sim calibrate\n"
                                         + _fragment_toml(rep) + "\n")
    if args.json:
        print(dumps(rep))
        return 0 if rep["converged"] else 4
    print(f"{'key':<24}{'start':>12}{'fitted':>12}{'std error':>12}   95 % interval")
    for k, f in rep["fitted"].items():
        print(f"{k:<24}{f['start']:>12.5g}{f['value']:>12.5g}{f['std_error']:>12.3g}   "
              f"[{f['ci95'][0]:.5g}, {f['ci95'][1]:.5g}]")
    print(f"rms residual {rep['rms_residual_m']:.3g} m over {rep['samples']} values, "
          f"{rep['simulations']} simulations; {rep['message']}")
    keys_ = list(rep["fitted"])
    for i, a in enumerate(keys_):
        for b in keys_[i + 1:]:
            print(f"correlation {a} / {b}: {rep['correlation'][a][b]:+.3f}")
    for a, b in rep["not_identifiable"]:
        print(f"NOT IDENTIFIABLE together from these data: {a} and {b}")
    print("scene fragment:\n" + _fragment_toml(rep))
    return 0 if rep["converged"] else 4
