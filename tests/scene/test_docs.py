"""docs/scene_keys.md is generated from the section dataclasses; it must not go stale."""

from pathlib import Path

from cable_sim.scene.docs import scene_keys_markdown
from cable_sim.scene.schema import keys_of
from cable_sim.scene.sections import SECTIONS

DOC = Path(__file__).resolve().parents[2] / "docs" / "scene_keys.md"


def test_scene_keys_reference_is_up_to_date():
    """Reference: the generator's output; regenerate with `make docs`."""
    assert DOC.read_text() == scene_keys_markdown(), "docs/scene_keys.md is stale: run make docs"


def test_every_key_has_help_and_a_row():
    """Every key of every section is documented (a key without help is a schema bug)."""
    text = scene_keys_markdown()
    for section, (_, cls, _) in SECTIONS.items():
        for name, k in keys_of(cls).items():
            assert k.help, f"{section}.{name} has no help text"
            assert f"| `{name}` |" in text
