"""Beam element kinds behind one interface (``base.Element``); each module is named for its
ANCF type and has its compiled kernels beside it; ``registry`` maps scene names to them."""
