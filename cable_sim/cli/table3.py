"""``cable-sim table3``: a scene's lives against the paper's Table 3, all 18 cells; with
``--fit``, the scene's unpublished assumptions fitted to them first."""

from cable_sim.cli.outputs import check_writable_folder
from cable_sim.io.jsonio import dumps
from cable_sim.scene import SceneError, load_scene


def add_table3_args(p):
    """The arguments of ``cable-sim table3``."""
    p.add_argument("scene", nargs="?", default="scenes/paper_table3.toml",
                   help="scene with the points elem1_top ... elem3_bottom (default "
                   "%(default)s)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (repeatable)")
    p.add_argument("--fit", nargs="?", const="all", metavar="NAMES",
                   help="fit assumptions to Table 3, starting from the scene's values "
                   "(comma-separated; all: fatigue.m, fatigue.Sc, clamp_x, clamp_z, "
                   "route_curvature, swing, pose2_at; clamp_angle on request)")
    p.add_argument("--max-sims", type=int, default=300,
                   help="simulation budget of the fit (default %(default)s)")
    p.add_argument("--starts", type=int, default=0, metavar="N",
                   help="with --fit: start from the best of the scene's values and N "
                   "random draws of the route and poses (N more simulations; default "
                   "%(default)s)")
    p.add_argument("--seed", type=int, default=1, help="the draws' random seed (default "
                   "%(default)s)")
    p.add_argument("--converged", type=int, default=16, metavar="N",
                   help="also run the same assumptions on the default element with N "
                   "elements (0: not; default %(default)s)")
    p.add_argument("--out", help="write table3.json and, with --fit, fitted.toml here")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _fitted_lines(rep):
    lines = [f"{'assumption':<18}{'start':>11}{'fitted':>11}{'std error':>11}   95 % interval"]
    for n, f in rep["fitted"].items():
        unit = f" {f['unit']}" if f["unit"] else ""
        lines.append(f"{n:<18}{f['start']:>11.4g}{f['value']:>11.4g}{f['std_error']:>11.3g}"
                     f"   [{f['ci95'][0]:.4g}, {f['ci95'][1]:.4g}]{unit}"
                     + ("  (at its bound)" if f["at_bound"] else ""))
    draws = f" ({rep['draws']} of them random starts)" if rep.get("draws") else ""
    lines.append(f"{rep['simulations']} simulations{draws}; {rep['message']}")
    con = rep.get("constraints")
    if con:
        from cable_sim.runs.paper_fit import ORDER_MARGIN
        b = con["bracket_on_arm_m"]
        short = [r for r, v in zip("ABCDEF", con["ordering"]) if v > 0]
        missed = ([f"order margin in {', '.join(short)}"] if short else []) + [
            k for k in ("swing", "bracket", "strain") if con[k] > 0]
        lines.append(f"constraints {'met' if con['met'] else 'NOT met'}: the paper's order "
                     f"in every row by >= {ORDER_MARGIN} in log10(goodman / none), |swing| "
                     f">= 0.1 rad, bracket on the arm (here x = {b[0]:.3f} m along it, "
                     f"{b[2]:+.3f} m off its line), peak strain {con['peak_strain']:.3f} "
                     "<= 0.1" + (f" (missed: {'; '.join(missed)})" if missed else ""))
    names = list(rep["fitted"])
    strong = [(a, b, rep["correlation"][a][b]) for i, a in enumerate(names)
              for b in names[i + 1:] if abs(rep["correlation"][a][b]) > 0.9]
    for a, b, c in strong:
        lines.append(f"correlation {a} / {b}: {c:+.3f}")
    for a, b in rep["not_identifiable"]:
        lines.append(f"NOT IDENTIFIABLE together from Table 3: {a} and {b}")
    return lines


def cmd_table3(args):
    """``cable-sim table3``; exit status 4 when a fit does not converge."""
    from cable_sim.runs import paper_fit, table3
    scene = load_scene(args.scene, args.overrides)
    table3.check_points(scene)
    if args.max_sims < 2:
        raise SceneError("--max-sims must be at least 2")
    if args.starts < 0:
        raise SceneError("--starts must be 0 or more")
    if args.converged < 0 or args.converged > 500:
        raise SceneError("--converged must be in 0..500 elements")
    out = check_writable_folder(args.out) if args.out else None
    progress = not (args.quiet or args.json)
    report, status = {"scene": str(args.scene)}, 0
    if args.fit is not None:
        names = (paper_fit.DEFAULT_FIT if args.fit == "all"
                 else [n.strip() for n in args.fit.split(",") if n.strip()])
        if not names:
            raise SceneError(f"--fit {args.fit!r} names no assumption to fit (known: "
                             f"{', '.join(paper_fit.ASSUMPTIONS)})")
        rep = paper_fit.fit_table3(scene, names, max_sims=args.max_sims, progress=progress,
                                   starts=args.starts, seed=args.seed)
        scene = rep.pop("scene")
        report["fit"] = {k: v for k, v in rep.items() if k != "comparison"}
        report["fit"]["scene_fragment"] = paper_fit.scene_fragment(scene)
        status = 0 if rep["converged"] else 4
    cycles, summary = table3.run_cycles(scene, progress=progress)
    model = table3.compare(table3.lives_from_cycles(cycles, scene.fatigue))
    report["model"] = {"element": scene.cable.element, "elements": scene.cable.elements,
                       "strain_recovery": scene.cable.strain_recovery,
                       "peak_strain": summary["peak_strain"]["value"], **model}
    conv = None
    if args.converged:
        csc = table3.converged_variant(scene, args.converged)
        cc, csum = table3.run_cycles(csc, progress=progress)
        conv = table3.compare(table3.lives_from_cycles(cc, csc.fatigue))
        report["converged"] = {"element": csc.cable.element, "elements": csc.cable.elements,
                               "peak_strain": csum["peak_strain"]["value"], **conv}
    if out:
        (out / "table3.json").write_text(dumps(report, indent=2) + "\n")
        if args.fit:
            (out / "fitted.toml").write_text("# fitted by cable-sim table3 --fit\n"
                                             + report["fit"]["scene_fragment"] + "\n")
    if args.json:
        print(dumps(report))
        return status
    if args.fit:
        print("\n".join(_fitted_lines(report["fit"])))
        print("scene fragment:\n" + report["fit"]["scene_fragment"])
    label = f"{scene.cable.element} x{scene.cable.elements}"
    clabel = f"ancf_cable x{args.converged}"
    print(f"Table 3 (Yoon, Park & Yim 2008), life in repeats: paper against {args.scene}"
          f" ({label}, peak strain {report['model']['peak_strain']:.3f})"
          + (f" and the converged model ({clabel})" if conv else ""))
    print(table3.format_comparison(model, conv, (label, clabel)))
    return status
