"""The mean-stress methods and the material parameters each needs: the one table of them.

Plain data (no numerics), so the scene loader checks a scene's ``fatigue.methods`` against
it before anything is simulated; ``mean_stress.py`` implements the formulas.
"""

#: method -> names of the ``[fatigue]`` parameters it needs (> 0), in formula order.
MEAN_STRESS_METHODS = {
    "none": (),
    "goodman": ("Su",),
    "gerber": ("Su",),
    "soderberg": ("Sy",),
    "morrow": ("sigma_f",),
    "swt": (),
    "walker": ("gamma",),
}

#: Every parameter some method needs.
STRENGTH_KEYS = ("Su", "Sy", "sigma_f", "gamma")


def material_parameters(source, methods):
    """The parameters ``methods`` need, read from ``source`` (attributes), as a dict."""
    names = {n for m in methods for n in MEAN_STRESS_METHODS[m]}
    return {n: getattr(source, n) for n in STRENGTH_KEYS if n in names}
