"""``cable-sim study``: error against run time over ladders of discretisations."""

from dataclasses import asdict

from cable_sim.cli.outputs import check_writable_folder
from cable_sim.io.jsonio import dumps
from cable_sim.mechanics.elements.registry import ELEMENT_KINDS
from cable_sim.scene import SceneError, load_scene


def add_study_args(p):
    """The arguments of ``cable-sim study``."""
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (repeatable)")
    p.add_argument("--quantity", choices=("life", "peak_strain", "tip"), default=None,
                   help="quantity whose error is measured (default: life for a dynamic scene "
                   "with a [fatigue] section, else peak_strain: the largest axial strain at "
                   "the points)")
    p.add_argument("--elements", help="comma-separated element kinds to compare (default: "
                   "all; the scene's own is the 'elements' ladder)")
    p.add_argument("--levels", type=int, default=3,
                   help="rungs per ladder, refinements by 2 (default %(default)s)")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="relative error to reach; the cheapest rung within it is reported "
                   "(default %(default)s)")
    p.add_argument("--out", help="write study.csv and study.png here")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def cmd_study(args):
    """``cable-sim study``."""
    from cable_sim.runs import study
    scene = load_scene(args.scene, args.overrides)
    if not 2 <= args.levels <= 8:
        raise SceneError("--levels must be in 2..8 (each rung doubles the work)")
    if not (args.tolerance > 0 and args.tolerance < float("inf")):
        raise SceneError(f"--tolerance must be a finite number > 0, got {args.tolerance}")
    kinds = [k.strip() for k in args.elements.split(",")] if args.elements else None
    for k in kinds or ():
        if k not in ELEMENT_KINDS:
            raise SceneError(f"--elements: unknown element kind {k!r} (known: "
                             f"{', '.join(ELEMENT_KINDS)})")
    quantity = args.quantity or study.default_quantity(scene)
    study.check_quantity(scene, quantity)
    out = check_writable_folder(args.out) if args.out else None
    rungs, refs = study.run_study(scene, quantity, args.levels,
                                  progress=not (args.json or args.quiet), elements=kinds)
    if out:
        study.write_csv(out / "study.csv", rungs)
        study.plot(out / "study.png", rungs, quantity, args.tolerance)
    best = study.cheapest(rungs, args.tolerance)
    if args.json:
        print(dumps({"quantity": quantity, "rungs": [asdict(r) for r in rungs],
                     "references": refs, "tolerance": args.tolerance,
                     "cheapest": None if best is None else asdict(best)}))
    else:
        print(study.format_study(rungs, refs, quantity, args.tolerance))
    return 0
