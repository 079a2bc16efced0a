"""``cable-sim fatigue``: rainflow, S-N damage and life of a measured history.

The curve and strengths come from ``--basquin`` and the options, or from a scene's
``[fatigue]`` section with ``--scene``; an option given overrides the scene, one not given
leaves the scene's value.  The record is counted as measured (ASTM E1049-85: the residue as
half cycles) unless ``--repeating`` says it is one period of a repeating motion.
"""

import dataclasses
import math

from cable_sim.fatigue.methods import COMPRESSIVE_MEAN, MEAN_STRESS_METHODS
from cable_sim.io.jsonio import dumps
from cable_sim.io.tables import read_column
from cable_sim.scene import FatigueSpec, SceneError, load_scene
from cable_sim.scene.checks import check_fatigue

#: command-line option -> [fatigue] key it sets
STRENGTH_OPTIONS = {"Su": "--Su", "Sy": "--Sy", "sigma_f": "--sigma-f", "gamma": "--gamma"}


def add_fatigue_args(p):
    """The arguments of ``cable-sim fatigue``."""
    p.add_argument("history", help="CSV with a t column and data columns")
    p.add_argument("--column", required=True, help="data column to count")
    p.add_argument("--basquin", metavar="m=..,Sc=..,Nc=..[,on=range][,Sd=..][,m2=..]",
                   help="S-N curve (Sc, Sd in the column's units after --scale)")
    p.add_argument("--scene", help="take the curve, strengths, methods, stress_factor and "
                   "hysteresis from a scene's [fatigue] section (options given override it)")
    p.add_argument("--Su", type=float, help="ultimate strength (Goodman, Gerber)")
    p.add_argument("--Sy", type=float, help="yield strength (Soderberg)")
    p.add_argument("--sigma-f", dest="sigma_f", type=float,
                   help="fatigue strength coefficient sigma_f' (Morrow)")
    p.add_argument("--gamma", type=float, help="Walker exponent, (0, 1]")
    p.add_argument("--methods", help="comma-separated mean-stress corrections (default: the "
                   "scene's, else goodman,gerber,none when --Su is given, else none)")
    p.add_argument("--compressive-mean", dest="compressive_mean", choices=COMPRESSIVE_MEAN,
                   help="goodman, gerber, soderberg at a compressive mean: tension_only (no "
                   "credit) or credit (default: the scene's, else tension_only)")
    p.add_argument("--scale", type=float, help="multiply the column by this (default: the "
                   "scene's stress_factor, else 1)")
    p.add_argument("--hysteresis", type=float, help="rainflow gate width (default: the "
                   "scene's, else 0)")
    p.add_argument("--repeating", action="store_true", help="the record is one period of a "
                   "repeating motion: count it closed on itself (default: ASTM E1049-85 "
                   "counting of the record, residue as half cycles)")
    p.add_argument("--start", type=float, help="count from this time, s (default: the first "
                   "sample)")
    p.add_argument("--end", type=float, help="count up to this time, s (default: the last "
                   "sample); with --repeating, start to end is the repeating period")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def parse_basquin(text):
    """``m=..,Sc=..,Nc=..[,on=..][,Sd=..][,m2=..]`` to ``[fatigue]`` keys."""
    kw = {}
    for part in text.split(","):
        if "=" not in part:
            raise SceneError(f"--basquin {text!r}: expected key=value pairs")
        k, v = part.split("=", 1)
        kw[k.strip()] = v.strip()
    unknown = set(kw) - {"m", "Sc", "Nc", "on", "Sd", "m2"}
    if unknown or not {"m", "Sc", "Nc"} <= set(kw):
        raise SceneError(f"--basquin {text!r}: needs m, Sc, Nc (optional on, Sd, m2)")
    out = {"curve": "basquin", "on": kw.get("on", "amplitude")}
    for k in ("m", "Sc", "Nc", "Sd", "m2"):
        if k not in kw:
            continue
        try:
            out[k] = float(kw[k])
        except ValueError:
            raise SceneError(f"--basquin {text!r}: {k} must be a number") from None
        if not math.isfinite(out[k]):
            raise SceneError(f"--basquin {text!r}: {k} must be finite")
    if out["on"] not in ("amplitude", "range"):
        raise SceneError(f"--basquin {text!r}: on must be amplitude or range")
    if min(out["m"], out["Sc"], out["Nc"]) <= 0 or out.get("Sd", 0) < 0 or out.get("m2", 0) < 0:
        raise SceneError(f"--basquin {text!r}: m, Sc, Nc must be > 0 (Sd, m2 >= 0)")
    return out


def _option(args, name, flag, positive=True):
    v = getattr(args, name)
    if v is None:
        return None
    if not math.isfinite(v) or (positive and v <= 0) or (not positive and v < 0):
        raise SceneError(f"{flag} must be a finite number {'> 0' if positive else '>= 0'}, "
                         f"got {v!r}")
    return v


def fatigue_spec(args):
    """The ``[fatigue]`` spec the options (over an optional scene) describe, checked."""
    if args.scene:
        scene = load_scene(args.scene)
        if not scene.fatigue_given and not args.basquin:
            raise SceneError(f"{args.scene}: has no [fatigue] section, so it has no S-N curve "
                             "to use; give --basquin m=..,Sc=..,Nc=..")
        fat = scene.fatigue
    elif args.basquin:
        fat = FatigueSpec(stress_factor=1.0)
    else:
        raise SceneError("give the S-N curve: --basquin m=..,Sc=..,Nc=.. or --scene SCENE")
    changes = parse_basquin(args.basquin) if args.basquin else {}
    for name, flag in STRENGTH_OPTIONS.items():
        v = _option(args, name, flag)
        if v is not None:
            changes[name] = v
    for name, flag, key in (("scale", "--scale", "stress_factor"),
                            ("hysteresis", "--hysteresis", "hysteresis")):
        v = _option(args, name, flag, positive=name == "scale")
        if v is not None:
            changes[key] = v
    if args.compressive_mean is not None:
        changes["compressive_mean"] = args.compressive_mean
    if args.methods is not None:
        methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
        for m in methods:
            if m not in MEAN_STRESS_METHODS:
                raise SceneError(f"--methods: unknown method {m!r} (known: "
                                 f"{', '.join(MEAN_STRESS_METHODS)})")
    elif args.scene:
        methods = fat.methods
    else:
        # without the strengths a correction needs, count without one (and say so)
        methods = ("goodman", "gerber", "none") if "Su" in changes else ("none",)
    changes["methods"] = methods
    fat = dataclasses.replace(fat, **changes)
    for m in fat.methods:
        for need in MEAN_STRESS_METHODS[m]:
            if getattr(fat, need) <= 0 and not (need == "sigma_f" and fat.curve == "strain_life"):
                raise SceneError(f"--methods has {m!r}, which needs {STRENGTH_OPTIONS[need]}")
    check_fatigue(fat, args.scene or "cable-sim fatigue")
    return fat


def _window(args, t, values):
    """The samples between --start and --end (both optional)."""
    if args.start is None and args.end is None:
        return t, values, None
    a = t[0] if args.start is None else args.start
    b = t[-1] if args.end is None else args.end
    for flag, v in (("--start", a), ("--end", b)):
        if not math.isfinite(v):
            raise SceneError(f"{flag} must be a finite time, got {v!r}")
    sel = (t >= a - 1e-9) & (t <= b + 1e-9)
    if b <= a or sel.sum() < 2:
        raise SceneError(f"{args.history}: --start {a:g} to --end {b:g} s holds "
                         f"{int(sel.sum())} samples (the record runs {t[0]:g} to {t[-1]:g} s)")
    return t[sel], values[sel], (float(a), float(b))


def cmd_fatigue(args):
    """``cable-sim fatigue``: the same counting and damage as ``life``, on a measured history."""
    from cable_sim.fatigue.assessment import life_table
    from cable_sim.runs.life import make_curve, material
    fat = fatigue_spec(args)
    t, values = read_column(args.history, args.column)
    t, values, window = _window(args, t, values)
    name = args.column
    res = life_table(t, values[:, None], [name], make_curve(fat), fat.methods, material(fat),
                     stress_factor=fat.stress_factor, hysteresis=fat.hysteresis,
                     closed=args.repeating,
                     cycle_time=window[1] - window[0] if window and args.repeating else None,
                     window_end=window[1] if window and args.repeating else None)
    counting = ("closed (the record repeats)" if args.repeating
                else "ASTM E1049-85, residue as half cycles")
    out = {"history": str(args.history), "column": name, "samples": len(t),
           "counted_closed": bool(args.repeating), "counting": counting,
           "stress_factor": fat.stress_factor, "methods": list(fat.methods),
           "cycles": res["cycles"][name].tolist(), "damage": res["damage_per_repeat"][name],
           "life_repeats": res["life_repeats"][name]}
    if args.json:
        print(dumps(out))
    else:
        print(f"{name}: {len(t)} samples x {fat.stress_factor:g}, {len(out['cycles'])} cycles "
              f"({counting})")
        unit = "repeat" if args.repeating else "record"
        for m, life in out["life_repeats"].items():
            print(f"  {m:<10} damage per {unit} {out['damage'][m]:.4e}   life {life:.4e} "
                  f"{unit}s")
        if fat.methods == ("none",) and not args.methods:
            print("  (no mean-stress correction: give --Su for Goodman and Gerber)")
    return 0
