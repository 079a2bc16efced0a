"""Work-precision study: convergence order, the per-run error estimate, the plot."""

from pathlib import Path

import numpy as np
import pytest

from cable_sim.runs import study
from cable_sim.scene import load_scene

ROOT = Path(__file__).resolve().parents[2]


def test_static_cantilever_converges_at_the_elements_theoretical_order():
    """Reference: the element interpolates the section gradients r_y, r_z linearly along
    the axis, so its bending (like a shear-deformable element with a linear rotation
    field) converges at order 2 in h; the observed order of the tip deflection under
    gravity must be 2 +- 0.15, and the reference is Richardson-extrapolated."""
    scene = load_scene(ROOT / "scenes" / "cantilever_gravity.toml",
                       ["cable.elements=2", "cable.element=\"ancf3243\""])
    rungs, refs = study.run_study(scene, "tip", levels=4, elements=["ancf3243"])
    orders = [r.order for r in rungs if np.isfinite(r.order)]
    print("\nobserved orders:", [f"{o:.3f}" for o in orders])
    assert refs["elements"]["method"] == "richardson"
    assert all(abs(o - 2.0) < 0.15 for o in orders)


@pytest.mark.parametrize("scene_name, variant, method", [
    ("cantilever_gravity.toml", "elements", "auto"),        # mesh doubling
    ("cantilever_tip_load.toml", "elements", "auto"),
    ("cantilever_swing.toml", "elements", "auto"),          # both; the mesh error dominates
    ("cantilever_swing.toml", "dt", "step_doubling")])
def test_error_estimate_within_factor_3_of_the_studys_true_error(scene_name, variant, method):
    """The per-run error_estimate against the error the study measures on the ladder that
    refines what the estimate measures (absolute errors)."""
    # ancf3243: its tip deflection converges as h^2 (ancf_cable's is nodally exact in statics)
    ov = [f"solver.error_estimate=\"{method}\"", "cable.element=\"ancf3243\""]
    if "swing" in scene_name:
        # mid-swing, with Newton converged far below the time-discretization error (at the
        # end of the ring-down that error is ~1e-9 m, the size of Newton's tolerance)
        ov += ["scene.duration=0.5", "solver.tol=1e-12", "solver.constraint_tol=1e-12"]
    scene = load_scene(ROOT / "scenes" / scene_name, ov)
    rungs, _ = study.run_study(scene, "tip", levels=3, elements=["ancf3243"])
    base = next(r for r in rungs if r.variant == variant)
    ratio = base.error_estimate / abs(base.quantity - base.reference)
    print(f"\n{scene_name}: estimate / true error = {ratio:.3f}")
    assert 1 / 3 <= ratio <= 3


def test_plot_is_a_png_with_one_line_per_variant(tmp_path):
    """The plot file is a valid PNG (signature, decodes) with one line per element kind."""
    from PIL import Image
    scene = load_scene(ROOT / "scenes" / "cantilever_gravity.toml", ["cable.elements=2"])
    rungs, refs = study.run_study(scene, "peak_strain", levels=3)
    n = study.plot(tmp_path / "study.png", rungs, "peak_strain", 0.05)
    assert n == 3 == len({r.variant for r in rungs})       # one line per element kind
    assert len({rf["value"] for rf in refs.values()}) == 1   # one common reference
    raw = (tmp_path / "study.png").read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    img = Image.open(tmp_path / "study.png")
    img.verify()
    assert img.size == (640, 480)
    best = study.cheapest(rungs, 0.05)
    assert best is not None and best.total_error <= 0.05


def test_the_reference_is_the_scenes_own_element_and_other_kinds_show_theirs():
    """Element kinds are different models (ancf3333 carries shear deformation, ancf3243's
    gravity tip converges from below as h^2): the common reference is the scene's own
    ladder's extrapolation, and each other ladder's own converged value is reported."""
    scene = load_scene(ROOT / "scenes" / "cantilever_gravity.toml",
                       ["cable.elements=2", "cable.element=\"ancf3243\""])
    rungs, refs = study.run_study(scene, "tip", levels=3, elements=["ancf3243", "ancf3333"])
    assert refs["elements"]["ladder"] == "elements" and "own" not in refs["elements"]
    other = refs["ancf3333 elements"]
    assert other["ladder"] == "elements" and other["value"] == refs["elements"]["value"]
    x = [r.quantity for r in rungs if r.variant == "ancf3333 elements"]
    assert abs(other["own"]["value"] - x[-1]) <= abs(x[-1] - x[-2]) * 2  # its own limit
    text = study.format_study(rungs, refs, "tip")
    assert "ancf3333 elements on their own converge to" in text
