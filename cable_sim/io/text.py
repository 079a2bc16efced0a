"""Numbers as the summaries print them."""

import math


def percent(rel):
    """A relative error estimate as ``~8.3 %``, ``~53 %``, ``~168 %`` (or ``inf``)."""
    if rel == "inf" or not math.isfinite(float(rel)):
        return "inf"
    p = 100 * float(rel)
    if p >= 1e4:
        return f"~{p:.1e} %"
    return f"~{p:.0f} %" if p >= 10 else f"~{p:.2g} %"
