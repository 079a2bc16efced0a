"""The ``cable-sim`` command line: run, life, fatigue, study, calibrate, table3, batch, view.

The one place that wires in ``ros_node`` (bag reading) and ``viz`` (Rerun).  Exit status:
0 done; 1 a batch run failed; 2 bad input (a file, key, value or sample: one line naming
it); 3 the solver cannot go on (time, step and cause); 4 a fit did not converge.
"""

import argparse
import importlib
import sys

import cable_sim
from cable_sim.io.errors import InputError
from cable_sim.solvers.errors import SolverError


def _function(module, name):
    return getattr(importlib.import_module(f"cable_sim.cli.{module}"), name)


def _command(module, name):
    def run(args):
        return _function(module, name)(args)
    return run


#: command -> (help, (module, function) adding its arguments, module, function)
COMMANDS = {
    "run": ("run a scene: installed state, dynamics, tip position, solver figures, joint "
            "reactions, error estimate", ("common", "add_scene_args"), "run", "cmd_run"),
    "life": ("run a scene and predict fatigue life per point of interest (Table 3)",
             ("common", "add_life_args"), "run", "cmd_life"),
    "fatigue": ("rainflow, S-N damage and life of a measured history",
                ("fatigue", "add_fatigue_args"), "fatigue", "cmd_fatigue"),
    "study": ("work-precision study: error against run time over ladders of elements, time "
              "step and element variants", ("study", "add_study_args"), "study", "cmd_study"),
    "calibrate": ("fit cable parameters to a measured clamped-cable test by nonlinear least "
                  "squares", ("calibrate", "add_calibrate_args"), "calibrate",
                  "cmd_calibrate"),
    "table3": ("compare a scene's lives with the paper's Table 3, all 18 cells; --fit fits "
               "its unpublished assumptions (S-N line, cable route, poses) to them",
               ("table3", "add_table3_args"), "table3", "cmd_table3"),
    "batch": ("run a manifest of scene variants (sweeps, trajectories) in parallel; "
              "resumable", ("batch", "add_batch_args"), "batch", "cmd_batch"),
    "view": ("convert a run folder or a bag into a Rerun recording", ("view", "add_view_args"),
             "view", "cmd_view"),
}


def parser(argv=None):
    """The argument parser of ``cable-sim``.  Given the command line ``argv``, only its
    command gets its arguments (and only that command's module is imported: a run does
    not import the batch runner's, the viewer's or the fit's); every command without."""
    argv = sys.argv[1:] if argv is None else argv
    chosen = next((a for a in argv if not a.startswith("-")), None)
    chosen = chosen if chosen in COMMANDS else None
    ap = argparse.ArgumentParser(prog="cable-sim", description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"cable-sim {cable_sim.__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND",
                            title="commands")
    for name, (help_, add, module, fn) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_,
                           formatter_class=argparse.ArgumentDefaultsHelpFormatter)
        if chosen in (None, name):
            _function(*add)(p)
        p.set_defaults(func=_command(module, fn), parser=p)
    return ap


def main(argv=None):
    """Entry point: parse, run, and turn known errors into one line and an exit status."""
    import warnings
    import numpy as np
    args = parser(argv).parse_args(argv)
    try:
        # overflow in a run that then fails is reported by its one-line error, not by
        # numpy's warnings first
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return args.func(args)
    except InputError as exc:
        print(f"cable-sim: error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"cable-sim: solver failed: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("cable-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
