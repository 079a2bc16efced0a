"""Scenes of routed cables for the dress-pack tests (built from dicts, no files)."""

import math

from cable_sim.scene.load import build_scene

D, E = 0.01, 1.0e7
G = E / (2 * 1.3)
EI = E * math.pi * D ** 4 / 64
GJ = G * math.pi * D ** 4 / 32


def routed(clips, length=0.5, elements=16, element="ancf_cable", gravity=(0.0, 0.0, 0.0),
           kind="static", density=1000.0, diameter=D, scene_extra=None, cable_extra=None,
           **sections):
    """A scene dict's Scene: one round cable routed by ``clips`` (dicts), no robot (an
    empty list: a free cable, held by [clamp] unless routed)."""
    raw = {"scene": {"kind": kind, "gravity": list(gravity), **(scene_extra or {})},
           "cable": {"length": length, "elements": elements, "element": element,
                     "section": "circle", "diameter": diameter, "density": density,
                     "youngs_modulus": E, "shear_modulus": G, **(cable_extra or {})}}
    if clips:
        raw["clips"] = clips
    for k, v in sections.items():
        raw[k] = v
    return build_scene(raw, "test-scene")
