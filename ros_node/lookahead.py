"""The look-ahead: the life of a planned trajectory, simulated offline in a worker process.

A ``trajectory_msgs/JointTrajectory`` is a plan; its life is ``run_job`` on the scene with
the plan's points as the trajectory. It runs in a process of its own (spawned at start-up
and warmed there), so it neither waits for the live simulation's thread nor slows it: a
thread in the node's process would share the interpreter lock with the live model and
starve while the node catches up. One plan at a time; a newer plan replaces a waiting one.
"""

import concurrent.futures
import multiprocessing
import os
import threading
import time

__all__ = ["LookaheadPool", "life_job"]


def life_job(scene, samples):
    """``run_job`` of ``scene`` on ``samples``: the summary's life entries (picklable)."""
    from cable_sim.runs.job import run_job

    s = run_job(scene, life=True, trajectory_samples=samples).summary
    return {k: s[k] for k in ("life_repeats", "critical_point", "cycle_time_s")}


def _warm():
    import cable_sim.runs.job  # noqa: F401  (imports and the compiled kernels' cache)
    return True


def _die_with(parent):
    """The worker's initializer: exit when the node's process is gone (killed, even by
    SIGKILL), so no orphan keeps computing or holds the node's stderr open."""
    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)
    threading.Thread(target=watch, daemon=True).start()


class LookaheadPool:
    """One worker process for look-ahead jobs.

    Parameters
    ----------
    scene : cable_sim.scene.Scene
        The scene jobs run (with ``scene.duration = 0`` and no error estimate).
    """

    def __init__(self, scene):
        self.scene = scene
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context("spawn"),
            initializer=_die_with, initargs=(os.getpid(),))
        self._pool.submit(_warm)

    def run(self, samples, timeout=None):
        """The life entries of the scene on ``samples`` (blocks; raises what the job raised)."""
        return self._pool.submit(life_job, self.scene, samples).result(timeout)

    def close(self):
        """Stop the worker (a running job is abandoned)."""
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:  # the worker this pool started, by its own handle
            if proc.is_alive():
                proc.terminate()
