"""``cable-sim view``: a Rerun recording of a run folder or a bag (the viewer's own options)."""


def add_view_args(p):
    """viz declares its options; it imports the Rerun SDK only when a conversion runs."""
    from viz.cli import add_view_arguments
    add_view_arguments(p)


def cmd_view(args):
    """``cable-sim view``."""
    from viz.cli import run_view
    return run_view(args, args.parser)
