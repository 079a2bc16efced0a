"""Which kernels a run uses: ``solver.kernels = "auto"`` resolved from the run's work.

The compiled (numba) kernels make a step cheaper but cost a one-off load in every process:
numba's import, its target initialisation and the cached dispatchers the run loads.  "auto"
picks numba when the steps' saving is expected to exceed that load::

    steps * (STEP_SAVING_S + ELEMENT_SAVING_S * elements) > LOAD_S

with ``steps = INSTALL_STEPS + duration / dt`` (``INSTALL_STEPS`` alone for a static scene).
Each run chooses for itself, the error estimate's companion runs too (so a run gives the same
numbers whoever starts it: the command line, a batch worker, a test); calibration and
studies, whose runs are compared with each other, choose once for all of them
(``repeats``, ``build.with_kernels``).

Figures (``benchmarks/bench_kernels.py``, three runs of it: CPU seconds, each a median of
3, warm numba cache; a shared 2-core VM where wall time ran about 2.4 times CPU time for
loads and steps alike, so the ratio the rule uses held in both; figures varied by up to
30 % between runs):

- load: 0.42 s (0.42-0.44; ``import numba`` 0.23 s of it), the first run of a fresh
  process less the second, with numba kernels less the same with numpy;
- saving a dynamic step (numpy Python stepper less the compiled path), ms at 3 / 16 / 48
  elements: cantilever_swing 0.63 / 0.85 / 1.05 (96 elements, sparse: 1.76); paper_robot
  0.60 / 0.61 / 0.28 (48 elements is sparse there, without the compiled loop); ancf3243
  on the swing 0.3-0.6 / 0.4-0.8.  ``0.5 ms + 10 us x elements`` follows the ancf_cable
  figures: break-even 630-790 steps on 3 and 16 elements, 430 on 48, 290 on 96.  Where it
  is off, it errs towards numba: a wrong numba costs at most the load, a wrong numpy grows
  with the run;
- the static solve of cantilever_tip_load saved 0.015 / 0.031 / 0.055 / 0.10 s at 16 / 48 /
  96 / 200 elements, 25-40 of the steps above: ``INSTALL_STEPS``.  A static scene then
  repays the load from about 1000 elements, beyond ``MAX_ELEMENTS``: it runs numpy.

So the 0.01 s swing (50 steps) runs numpy and the 2 s one (2040 steps) numba; a run whose
length is open (the live node's trajectory) runs numba.  The choice depends on the scene
alone, never on what a process ran before: a run is reproducible to the last bit.
(The module's name leaves it out of numba's cache key, which hashes the files named
``*kernels*``: ``cable_sim._kernel_cache_dir``.)
"""

import math

from cable_sim.mechanics.trajectory import Trajectory

#: One-off cost of the compiled kernels in a process, CPU s (module docstring).
LOAD_S = 0.42
#: CPU seconds the compiled kernels save a step: this plus ``ELEMENT_SAVING_S`` an element.
STEP_SAVING_S = 0.5e-3
ELEMENT_SAVING_S = 10e-6
#: The installed-state (static) solve's saving, in steps.
INSTALL_STEPS = 40


def run_steps(scene, trajectory=None):
    """Steps a run of ``scene`` is expected to take, the installed state included; inf for
    an open-ended run (a robot scene without a duration whose trajectory has no end)."""
    if not scene.dynamic:
        return INSTALL_STEPS
    duration = scene.scene.duration
    if duration <= 0 and scene.has_robot:
        if not isinstance(trajectory, Trajectory):
            return math.inf                        # a live trajectory: as long as it runs
        duration = trajectory.duration
    return INSTALL_STEPS + duration / scene.solver.dt


def choose_kernels(scene, trajectory=None, repeats=1):
    """``"numba"`` or ``"numpy"``: ``solver.kernels``, with ``"auto"`` resolved by the rule
    of the module docstring for ``repeats`` runs of the scene (``trajectory``: the run's,
    for a robot scene's duration)."""
    kernels = scene.solver.kernels
    if kernels != "auto":
        return kernels
    elements = scene.cable.elements + sum(c.elements for c in scene.cables)
    saving = repeats * run_steps(scene, trajectory) * (STEP_SAVING_S + ELEMENT_SAVING_S * elements)
    return "numba" if saving > LOAD_S else "numpy"
