"""``cable-sim view``: turn a run folder or a bag into a Rerun recording.

This module imports no Rerun at import time, so the ``cable-sim`` parser can
register the subcommand (:func:`add_view_arguments`, :func:`run_view`) without
paying for the SDK, and ``cable_sim`` itself stays free of it.

Exit status: 0 on success, 2 when the source is neither a run folder nor a bag
(or is both), 1 when its content cannot be converted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["add_view_arguments", "default_output", "detect_source", "main_view", "run_view"]

_RUN_FILES = ("summary.json", "frames.npz")


def detect_source(path: str | Path) -> str | None:
    """What ``path`` is: ``"run"``, ``"bag"``, ``"both"`` or None.

    A run folder holds ``summary.json`` or ``frames.npz``; a bag is an
    ``.mcap`` file or a directory holding ``metadata.yaml`` or ``*.mcap``.
    """
    path = Path(path)
    if path.is_file():
        return "bag" if path.suffix == ".mcap" else None
    if not path.is_dir():
        return None
    run = any((path / f).is_file() for f in _RUN_FILES)
    bag = (path / "metadata.yaml").is_file() or any(path.glob("*.mcap"))
    return "both" if run and bag else "run" if run else "bag" if bag else None


def default_output(source: str | Path) -> Path:
    """``<source>.rrd`` beside the source: ``out/`` gives ``out.rrd``, ``b.mcap`` gives ``b.rrd``."""
    path = Path(source).resolve()
    if path.is_file():
        return path.with_suffix(".rrd")
    return path.with_name(path.name + ".rrd")


def add_view_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``view`` arguments to ``parser`` (a subcommand's parser, say).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser to extend.

    Returns
    -------
    argparse.ArgumentParser
        The same parser.
    """
    parser.add_argument(
        "source",
        metavar="BAG_OR_OUTDIR",
        type=Path,
        help="run folder (summary.json, history.csv, frames.npz) or bag (directory or .mcap)",
    )
    parser.add_argument("-o", "--output", type=Path, metavar="RRD", help="recording to write (default: <source>.rrd)")
    parser.add_argument(
        "--kind",
        choices=("auto", "run", "bag"),
        default="auto",
        help="what the source is (default: detected from the files it holds)",
    )
    parser.add_argument(
        "--color-by",
        choices=("damage", "damage_rate", "stress", "strain", "markers"),
        default=None,
        help="field that colours the cable, on a fixed scale (default: damage when the source has it; "
        "markers: a bag's own marker colours)",
    )
    parser.add_argument(
        "--label",
        action="append",
        default=[],
        metavar="POINT",
        help="also name this point of interest in the 3-D view (repeatable; the critical point is always named)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return parser


def run_view(args: argparse.Namespace, parser: argparse.ArgumentParser | None = None) -> int:
    """Carry out ``view`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        From a parser set up by :func:`add_view_arguments`.
    parser : argparse.ArgumentParser, optional
        Used to report a bad source as a usage error (exit 2); without it the
        message goes to stderr and 2 is returned.

    Returns
    -------
    int
        The exit status.
    """
    kind = detect_source(args.source) if args.kind == "auto" else args.kind
    problem = None
    if not args.source.exists():
        problem = f"{args.source} does not exist"
    elif kind is None:
        problem = (
            f"{args.source} is neither a run folder (summary.json or frames.npz) "
            "nor a bag (metadata.yaml or .mcap)"
        )
    elif kind == "both":
        problem = f"{args.source} holds both a run's files and a bag's; choose with --kind run|bag"
    if problem:
        if parser is not None:
            parser.error(problem)  # exits 2 with the usage line
        print(f"cable-sim view: error: {problem}", file=sys.stderr)
        return 2
    output = args.output or default_output(args.source)

    from viz.convert import convert  # the Rerun SDK is loaded only now

    try:
        result = convert(args.source, output, kind, color_by=args.color_by, labels=args.label)
    except (OSError, ValueError) as exc:
        print(f"cable-sim view: error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        span = result.time_range
        when = f"sim_time {span[0]:g} to {span[1]:g} s" if span else "no timed data"
        groups = ", ".join(result.plot_groups) or "none"
        colour = f", colour: {result.color_by}" if result.color_by else ""
        print(f"wrote {output} ({kind} {result.name!r}: {result.frames} frames, {when}, plots: {groups}{colour})")
        for note in result.notes:
            print(f"note: {note}")
        print(f"open it with: rerun {output}")
    return 0


def main_view(argv: list[str] | None = None) -> int:
    """``cable-sim view BAG_OR_OUTDIR -o run.rrd`` as a stand-alone entry point.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``view``; ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        The exit status (a bad source exits 2 through ``SystemExit``).
    """
    parser = add_view_arguments(
        argparse.ArgumentParser(
            prog="cable-sim view",
            description="Convert a run folder or a bag into a Rerun .rrd recording (no viewer is started).",
        )
    )
    return run_view(parser.parse_args(argv), parser)


if __name__ == "__main__":
    sys.exit(main_view())
