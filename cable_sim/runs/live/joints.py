"""A joint sample's positions in the scene's joint order, or why the sample is rejected.

Incoming names are mapped (``joint_map``) onto the robot's joints; joints the scene does not
know are ignored (and reported), a missing scene joint or a non-finite position rejects the
sample with one of ``health.REJECT_KINDS``.
"""

import numpy as np

__all__ = ["Rejected", "joint_vector"]


class Rejected(Exception):
    """A sample kept out of the model: ``kind`` (``health.REJECT_KINDS``) and why."""

    def __init__(self, kind, message):
        super().__init__(message)
        self.kind = kind


def joint_vector(names, positions, joints, known, joint_map, ignored, held=None):
    """Positions (len(joints),) in the order of ``joints`` (the scene's) from a sample's
    ``names`` and ``positions``; ``known``: every joint the robot has; names it lacks are
    added to the set ``ignored``; ``held``: joint -> value of joints a sample may leave out
    (massless, held at their installation value as offline).  Raises ``Rejected``."""
    held = held or {}
    names = [joint_map.get(n, n) for n in names]
    positions = np.asarray(positions, float).reshape(-1)
    if len(names) != len(positions):
        raise Rejected("nan", f"{len(names)} names but {len(positions)} positions")
    index = {n: i for i, n in enumerate(names)}
    unknown = [n for n in names if n not in known]
    missing = [j for j in joints if j not in index and j not in held]
    if missing and unknown:
        raise Rejected("unknown_joint", f"unknown joint(s) {', '.join(unknown)} and "
                       f"joint(s) missing: {', '.join(missing)} (the scene has "
                       f"{', '.join(sorted(known))}; map names with the "
                       "joint_names parameter)")
    if missing:
        raise Rejected("missing_joint", f"joint(s) missing: {', '.join(missing)}")
    ignored.update(unknown)
    q = np.array([positions[index[j]] if j in index else held[j] for j in joints])
    bad = [joints[i] for i in np.flatnonzero(~np.isfinite(q))]
    if bad:
        raise Rejected("nan", f"non-finite position for joint(s) {', '.join(bad)}")
    return q
