"""Fixtures of the replay tests: the URDF scene's life run (tests/viz/helpers.py), once a session.

It is the same ``run_job`` as ``cable-sim life --out``, about 2 s here.
"""

from __future__ import annotations

import pytest

from tests.viz.helpers import write_urdf_scene


@pytest.fixture(scope="session")
def urdf_run(tmp_path_factory):
    """``(scene path, JobResult, output folder)`` of the URDF scene's life run, written as ``--out`` does."""
    from cable_sim.cli.outputs import OutputFolder, result_files
    from cable_sim.runs.job import history_units
    from cable_sim.runs.job import run_job
    from cable_sim.scene import load_scene

    root = tmp_path_factory.mktemp("urdf_run")
    scene_path = write_urdf_scene(root)
    job = run_job(load_scene(scene_path), life=True, frames=True)
    out = root / "out"
    with OutputFolder(out) as folder:
        folder.commit(result_files(job.summary, job.columns, history_units(job), job.frames))
    return scene_path, job, out
