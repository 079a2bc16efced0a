"""Constraints as data: clamps, the bracket joint, robot joints and bodies, each a set of
rows with a ``role`` that says what its reaction means (``dot.Role``)."""
