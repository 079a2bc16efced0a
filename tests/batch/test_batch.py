"""The batch runner: manifest validation, sweep expansion, run identity, the process pool
and Dask back-ends, resuming a killed batch, failed runs.

The reference of every run is the single-run API, ``cable_sim.runs.job.run_job``; the batch's
runs are shortened paper scenes (one 1 s motion cycle at dt = 2 ms) to keep the suite lean.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cable_sim.batch.identity import resolve, run_hash
from cable_sim.batch.manifest import expand, load_manifest
from cable_sim.batch.worker import execute_run
from cable_sim.cli import main
from cable_sim.cli.common import bag_samples
from cable_sim.io.jsonio import dumps
from cable_sim.runs.job import run_job
from cable_sim.scene import load_scene
from cable_sim.solvers.errors import SolverError

ROOT = Path(__file__).resolve().parents[2]


def main_batch(argv):
    """``cable-sim batch ARGV...``."""
    return main(["batch", *argv])
PAPER = ROOT / "scenes" / "paper_robot.toml"

#: One 1 s cycle at dt = 2 ms instead of two 4 s cycles at 1 ms (about 16x less work), and
#: only the time companion of the error estimate (a 4 ms run: cheap, fills the error columns).
FAST = [("trajectory.repeat", 1), ("solver.dt", 2e-3),
        ("trajectory.times", [0.0, 0.25, 0.5, 0.75, 1.0]),
        ("solver.error_estimate", "step_doubling")]
FAST_TOML = "\n".join(f"{k} = {json.dumps(v)}" for k, v in FAST)
TIMING = {"run_time_s", "solve_time_s", "companion_run_time_s"}
T_SWING = [0.0, 0.25, 0.5, 0.75, 1.0]
Q_SWING = [0.0, 0.2, 0.4, 0.2, 0.0]

#: The reference manifest: a 2-point sweep, a CSV trajectory run and a bag trajectory run.
MANIFEST = f"""
[batch]
scene = {json.dumps(str(PAPER))}
description = "test sweep"

[batch.set]
{FAST_TOML}

[sweep]
cable.length = [0.29, 0.31]

[[runs]]
name = "csv"
trajectory = "swing.csv"

[[runs]]
name = "bag"
trajectory = "swing_bag"
"""


def _write_inputs(folder):
    from ros_node.bag import write_trajectory_bag
    rows = "\n".join(f"{t},{q}" for t, q in zip(T_SWING, Q_SWING))
    (folder / "swing.csv").write_text(f"t,joint_1\n{rows}\n")
    write_trajectory_bag(folder / "swing_bag", T_SWING, ["joint_1"], [[q] for q in Q_SWING])
    path = folder / "sweep.toml"
    path.write_text(MANIFEST)
    return path


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    """The reference manifest run uninterrupted on the local pool (2 workers)."""
    folder = tmp_path_factory.mktemp("batch")
    manifest = _write_inputs(folder)
    out = folder / "ref"
    assert main_batch([str(manifest), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    return manifest, out


def _records(out):
    res = json.loads((out / "results.json").read_text())
    return res, {e["name"]: json.loads((out / e["summary"]).read_text()) for e in res["runs"]}


def _strip(summary):
    """A summary without the batch record and the timing entries (which differ by run)."""
    out = {k: v for k, v in summary.items() if k not in TIMING and k != "batch"}
    if "error_estimate" in out:
        out["error_estimate"] = {k: v for k, v in out["error_estimate"].items()
                                 if k not in TIMING}
    return out


def _table(out):
    """results.csv as rows of dicts, without the run time column."""
    with open(out / "results.csv") as f:
        return [{k: v for k, v in row.items() if k != "run_time_s"} for row in csv.DictReader(f)]


def test_batch_runs_equal_single_run_job(ref):
    """Reference: run_job on the same scene and overrides in this process (same code path,
    so the summaries, life numbers included, are equal to the last bit)."""
    manifest, out = ref
    res, recs = _records(out)
    cases = {"sweep-000": ([*FAST, ("cable.length", 0.29)], None),
             "sweep-001": ([*FAST, ("cable.length", 0.31)], None),
             "csv": ([*FAST, ("trajectory.csv", str(manifest.parent / "swing.csv"))], None),
             "bag": (FAST, bag_samples(manifest.parent / "swing_bag", "joint_trajectory"))}
    assert [e["name"] for e in res["runs"]] == list(cases)
    rows = _table(out)
    for name, (overrides, samples) in cases.items():
        job = run_job(load_scene(PAPER, overrides), trajectory_samples=samples)
        expected = json.loads(dumps(job.summary))
        assert _strip(recs[name]) == _strip(expected), name
        assert recs[name]["batch"]["status"] == "ok"
        # results.csv: one row per point, the life and damage rate of the summary
        mine = [r for r in rows if r["name"] == name]
        assert [r["point"] for r in mine] == [p["name"] for p in expected["points"]]
        for r in mine:
            for m in ("goodman", "gerber", "none"):
                assert float(r[f"life_{m}"]) == float(expected["life_repeats"][r["point"]][m])
                assert (float(r[f"damage_rate_{m}_per_s"])
                        == expected["damage_rate_per_s"][r["point"]][m])
            assert r["critical_point"] == expected["critical_point"]
            assert float(r["error_life_rel"]) == expected["error_estimate"]["life_rel"]
            assert r["cable.length"] == str(dict(overrides).get("cable.length", 0.3))
    # the ranking is by the critical point's life (first method), longest first
    lives = {n: float(recs[n]["life_repeats"][recs[n]["critical_point"]]["goodman"])
             for n in cases}
    assert res["ranking"] == sorted(lives, key=lambda n: (-lives[n], n))
    # the same motion read from a CSV file and from a bag is the same simulation
    assert recs["csv"]["life_repeats"] == recs["bag"]["life_repeats"]


def test_killed_batch_resumes_without_rerunning(ref, tmp_path):
    """Reference: the uninterrupted batch's table. A batch killed (SIGKILL) after its first
    run finished, then run again, gives the same table and does not redo finished runs."""
    manifest, ref_out = ref
    out = tmp_path / "killed"
    code = ("import sys; from cable_sim.cli import main; "
            f"sys.exit(main(['batch', {str(manifest)!r}, '--out', {str(out)!r}, '--workers', '1']))")
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("runs/*/summary.json")):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no run finished"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the batch and its pool worker
        proc.wait()
    finished = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/summary.json")}
    assert 1 <= len(finished) < 4

    rc, report = _main_json([str(manifest), "--out", str(out), "--workers", "2", "--quiet"])
    assert rc == 0
    assert report["session"] == {"ran": 4 - len(finished), "skipped": len(finished),
                                 "out": str(out)}
    assert {p: p.stat().st_mtime_ns for p in finished} == finished  # not written again
    assert _table(out) == _table(ref_out)
    # and once more: nothing left to run
    rc, report = _main_json([str(manifest), "--out", str(out), "--quiet"])
    assert (rc, report["session"]["ran"], report["session"]["skipped"]) == (0, 0, 4)


def _main_json(argv):
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main_batch(argv + ["--json"])
    return rc, json.loads(buf.getvalue())


def test_dask_local_cluster_equals_local_pool(ref, tmp_path):
    """Reference: the local process pool's batch. The same manifest on a Dask
    LocalCluster (2 worker processes, 1 thread each), through its tcp:// address."""
    distributed = pytest.importorskip("dask.distributed")
    manifest, ref_out = ref
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        rc = main_batch([str(manifest), "--out", str(out), "--scheduler",
                         cluster.scheduler_address, "--quiet"])
    assert rc == 0
    assert _table(out) == _table(ref_out)
    _, mine = _records(out)
    _, theirs = _records(ref_out)
    assert {n: _strip(s) for n, s in mine.items()} == {n: _strip(s) for n, s in theirs.items()}


def test_bad_runs_are_reported_and_the_others_go_on(ref, tmp_path, capsys):
    """Reference: the reference batch's sweep-000, the same resolved scene in another
    manifest (so the same run id and life). Bad trajectories (time not increasing, a jump
    over the joint's velocity limit), an inconsistent material and a wrong bag topic fail
    their run alone, with the error message, and the exit status is 1."""
    manifest, ref_out = ref
    bad = tmp_path / "bad.toml"
    bad.write_text(f"""
[batch]
scene = {json.dumps(str(PAPER))}
[batch.set]
{FAST_TOML}
[[runs]]
name = "good"
set = {{ cable.length = 0.29 }}
[[runs]]
name = "time-back"
set = {{ trajectory.times = [0.0, 0.25, 0.2, 0.75, 1.0] }}
[[runs]]
name = "too-fast"
set = {{ trajectory.times = [0.0, 0.05, 0.1, 0.15, 0.2] }}
[[runs]]
name = "poisson"
set = {{ cable.shear_modulus = 1.0e8 }}
[[runs]]
name = "no-topic"
trajectory = {json.dumps(str(manifest.parent / "swing_bag"))}
topic = "nothing_here"
""")
    out = tmp_path / "out"
    assert main_batch([str(bad), "--out", str(out), "--workers", "2", "--quiet"]) == 1
    table = capsys.readouterr().out
    res, recs = _records(out)
    status = {e["name"]: (e["status"], e["error"]) for e in res["runs"]}
    assert status["good"] == ("ok", None)
    assert "trajectory.times is not increasing at waypoint 2" in status["time-back"][1]
    assert "velocity limit 3" in status["too-fast"][1]
    assert "Poisson's ratio 1" in status["poisson"][1]
    assert "nothing_here" in status["no-topic"][1]
    assert all(s == "failed" for n, (s, _) in status.items() if n != "good")
    _, ref_recs = _records(ref_out)
    assert recs["good"]["batch"]["run_id"] == ref_recs["sweep-000"]["batch"]["run_id"]
    assert recs["good"]["life_repeats"] == ref_recs["sweep-000"]["life_repeats"]
    rows = _table(out)
    assert [r["status"] for r in rows if r["name"] == "too-fast"] == ["failed"]
    assert "Failed runs (4)" in table and "time-back" in table


def test_solver_errors_fail_the_run(monkeypatch):
    """Reference: SolverError's contract (the integrator cannot go on): the worker function
    returns a failed run with the message instead of raising."""
    import cable_sim.batch.worker

    def diverge(*args, **kw):
        raise SolverError("Newton failed at t=0.1 s with dt=1e-9")
    monkeypatch.setattr(cable_sim.batch.worker, "run_job", diverge)
    res = execute_run({"scene": {}, "samples": None})
    assert (res["status"], res["error_type"]) == ("failed", "SolverError")
    assert "Newton failed" in res["error"]


BASE = f"[batch]\nscene = {json.dumps(str(PAPER))}\n"


@pytest.mark.parametrize("text, needle", [
    ("[batch]\nscene = 'x.toml'\n[sweeps]\n", "unknown section [sweeps]"),
    ("[batch]\nscnee = 'paper.toml'\n", "unknown key batch.scnee"),
    ("[batch]\ndescription = 'no scene'\n", "missing key batch.scene"),
    ("[sweep]\ncable.length = [0.3]\n", "missing section [batch]"),
    ("[batch\n", "not valid TOML"),
    (BASE + "[sweep]\ncable.lenght = [0.3]\n", "[sweep] cable.lenght: unknown scene key"),
    (BASE + "[sweep]\ncabel.length = [0.3]\n", "unknown scene section [cabel]"),
    (BASE + "[sweep]\ncable.length = 0.3\n", "[sweep] cable.length must be a non-empty list"),
    (BASE + "[sweep]\ncable.length = []\n", "[sweep] cable.length must be a non-empty list"),
    (BASE + "[sweep]\ncable.length = [0.3, 'long']\n", "cable.length must be a number"),
    (BASE + "[sweep]\ncable.length = [-0.3]\n", "cable.length must be > 0"),
    (BASE + "[sweep]\nsolver.newton = ['sometimes']\n", "must be one of modified, full"),
    (BASE + "[sweep]\nmaterial = [{ name = 'a', cable.youngs_modulu = 1e8 }]\n",
     "[sweep] material[0] cable.youngs_modulu: unknown scene key"),
    (BASE + "[sweep]\ncable.damping = [0.0]\nm = [{ cable.damping = 0.1 }]\n",
     "cable.damping is swept by both"),
    (BASE + "[sweep]\nlinks.mass = [1.0]\n", "[[links]] entries cannot be overridden"),
    (BASE + "[batch.set]\nsolver.dtt = 1e-3\n", "[batch.set] solver.dtt: unknown scene key"),
    (BASE + "[batch.set]\nsolver.dt = 'fast'\n", "solver.dt must be a number"),
    (BASE + "[[runs]]\nsett = { cable.length = 0.3 }\n", "unknown key runs[0].sett"),
    (BASE + "[[runs]]\ntrajectory = 'nowhere.csv'\n", "runs[0].trajectory = 'nowhere.csv': "
     "no such file"),
    (BASE + "[[runs]]\ntrajectory = 'bad.toml'\n", "expected a .csv or .mcap file"),
    (BASE + "[sweep]\ncable.length = [0.3]\n[[runs]]\nname = 'sweep-000'\n",
     "sweep-000 given twice"),
    ("[batch]\nscene = 'missing.toml'\n", "missing.toml: no such scene file"),
])
def test_manifest_errors_name_the_key_and_file(tmp_path, capsys, text, needle):
    """Reference: the scene files' contract (DESIGN.md, user contracts): an unknown,
    missing or ill-typed key is an error naming the key and the file; exit status 2."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main_batch([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(tmp_path) in err
    assert not (tmp_path / "out").exists()


def test_sweep_is_the_cartesian_product(tmp_path):
    """Reference: itertools.product order written out by hand (last axis fastest), fixed
    overrides first, grouped axes setting their keys together, [[runs]] after the sweep."""
    path = tmp_path / "m.toml"
    path.write_text(BASE + """
[batch.set]
solver.dt = 2e-3
[sweep]
cable.length = [0.28, 0.32]
material = [
  { name = "soft", cable.youngs_modulus = 4.0e8, cable.shear_modulus = 2.0e8 },
  { name = "stiff", cable.youngs_modulus = 8.0e8, cable.shear_modulus = 4.0e8 },
]
"cable.damping" = [0.0, 0.005, 0.01]
[[runs]]
name = "extra"
set = { cable.origin = [-0.06, 0.0, 0.5] }
""")
    specs = expand(load_manifest(path))
    mat = {"soft": (4.0e8, 2.0e8), "stiff": (8.0e8, 4.0e8)}
    expected = [(L, m, d) for L in (0.28, 0.32) for m in ("soft", "stiff")
                for d in (0.0, 0.005, 0.01)]
    assert len(specs) == 13
    for n, (spec, (L, m, d)) in enumerate(zip(specs, expected)):
        assert spec.name == f"sweep-{n:03d}"
        assert spec.overrides == (("solver.dt", 2e-3), ("cable.length", L),
                                  ("cable.youngs_modulus", mat[m][0]),
                                  ("cable.shear_modulus", mat[m][1]), ("cable.damping", d))
        assert spec.labels == (("material", m),)
    assert specs[-1].name == "extra"
    assert specs[-1].overrides == (("solver.dt", 2e-3), ("cable.origin", (-0.06, 0.0, 0.5)))


def test_run_identity_is_the_resolved_scene_and_file_contents(tmp_path):
    """Reference: the definition of a run's identity (batch.run_hash): equal for the same
    resolved scene written differently or moved, different when any input changes."""
    a = load_scene(PAPER)
    moved = tmp_path / "elsewhere.toml"
    moved.write_text("# a comment\n" + PAPER.read_text().replace("length = 0.3", "length = 0.30"))
    assert run_hash(a) == run_hash(load_scene(moved))  # same scene, another path and spelling
    assert run_hash(a) == run_hash(load_scene(PAPER, [("solver.rho_inf", 0.8)]))  # its value
    assert run_hash(a) != run_hash(load_scene(PAPER, [("cable.length", 0.31)]))
    # a trajectory file counts by its contents, not its name
    for name, rows in (("one.csv", "0,0\n1,0.3\n"), ("two.csv", "0,0\n1,0.3\n"),
                       ("three.csv", "0,0\n1,0.4\n")):
        (tmp_path / name).write_text("t,joint_1\n" + rows)
    h = {n: run_hash(load_scene(PAPER, [("trajectory.csv", str(tmp_path / n))]))
         for n in ("one.csv", "two.csv", "three.csv")}
    assert h["one.csv"] == h["two.csv"] != h["three.csv"]
    # trajectory samples (bags) are part of the identity
    s1 = ([0.0, 1.0], ["joint_1"], [[0.0], [0.3]], None)
    s2 = ([0.0, 1.0], ["joint_1"], [[0.0], [0.31]], None)
    assert run_hash(a, s1) != run_hash(a, s2) != run_hash(a)
    # a manifest's resolution gives the same identity; file names in it are its own
    m = tmp_path / "m.toml"
    m.write_text(BASE)
    man = load_manifest(m)
    assert resolve(man, expand(man)[0]).run_hash == run_hash(a)
    m.write_text(BASE + "[batch.set]\ntrajectory.csv = 'two.csv'\n")
    man = load_manifest(m)
    assert resolve(man, expand(man)[0]).run_hash == h["one.csv"]


