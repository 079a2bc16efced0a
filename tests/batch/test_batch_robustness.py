"""Batch folders that were tampered with, shared or lost a worker (issue 17).

References: the batch's own first run (the records it wrote are the expected results).
The runs are the paper scene cut to 0.05 s (see tests/cli/conftest.py).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path


from cable_sim.batch.store import FolderLock
from tests.cli.conftest import cli, inputs  # noqa: F401 - the fixture

ROOT = Path(__file__).resolve().parents[2]


def _manifest(folder, lengths=(0.29, 0.31), extra=""):
    (folder / "m.toml").write_text(f"""
[batch]
scene = "p.toml"
{extra}
[sweep]
cable.length = {list(lengths)}
""")
    return folder / "m.toml"


def _batch_json(*args):
    rc, out, err = cli("batch", *args, "--json", "--quiet")
    return rc, (json.loads(out) if out else None), err


def _records(out):
    return {p.parent.name: p for p in (out / "runs").glob("*/summary.json")}


def test_tampered_records_are_run_again(inputs):
    """A record replaced by [], {"batch": null}, a folder, or with a hand-edited life is not
    trusted: the run is done again and its record restored."""
    _manifest(inputs)
    rc, first, err = _batch_json("m.toml", "--out", "b", "--workers", "1")
    assert rc == 0, err
    recs = _records(inputs / "b")
    assert len(recs) == 2
    (rid, path), (_, other) = sorted(recs.items())
    good = json.loads(path.read_text())
    for tamper in ("[]", '{"batch": null}', "folder", "edited"):
        if tamper == "folder":
            path.unlink()
            path.mkdir()
        elif tamper == "edited":
            rec = json.loads(path.read_text())
            crit = rec["critical_point"]
            rec["life_repeats"][crit]["goodman"] = 1e30
            path.write_text(json.dumps(rec))
        else:
            path.write_text(tamper)
        rc, res, err = _batch_json("m.toml", "--out", "b", "--workers", "1")
        assert rc == 0, (tamper, err)
        assert res["session"]["ran"] == 1 and res["session"]["skipped"] == 1, tamper
        again = json.loads(path.read_text())
        assert again["life_repeats"] == good["life_repeats"], tamper
    assert json.loads(other.read_text())["batch"]["digest"]


def test_second_batch_on_a_locked_folder_stops_at_once(inputs):
    _manifest(inputs)
    with FolderLock(inputs / "b"):
        rc, out, err = cli("batch", "m.toml", "--out", "b", "--quiet")
    assert rc == 2
    assert "another cable-sim batch" in err and f"pid {os.getpid()}" in err
    assert not (inputs / "b" / "runs").exists()      # it ran nothing
    rc, _, err = cli("batch", "m.toml", "--out", "b", "--quiet")   # lock released
    assert rc == 0, err


def _children(pid):
    out = subprocess.run(["ps", "-ww", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [(int(line.split()[0]), line) for line in out.strip().splitlines()]


def test_runs_of_a_killed_worker_are_run_again(inputs):
    """Reference: every run ok.  The pool's worker process is killed (SIGKILL) during the
    first run; the runs it took down are run again in a fresh pool, not marked failed."""
    _manifest(inputs, lengths=(0.28, 0.29, 0.30), extra='[batch.set]\nscene.duration = 0.6')
    code = ("import sys; from cable_sim.cli import main; "
            "sys.exit(main(['batch', 'm.toml', '--out', 'b', '--workers', '1', '--json', "
            "'--quiet']))")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=inputs, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    killed = None
    deadline = time.monotonic() + 120
    try:
        while killed is None and time.monotonic() < deadline and proc.poll() is None:
            workers = [p for p, args in _children(proc.pid)
                       if "spawn_main" in args and "resource_tracker" not in args]
            if workers:
                time.sleep(1.0)    # let it import and start its run
                os.kill(workers[0], signal.SIGKILL)
                killed = workers[0]
            time.sleep(0.05)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert killed is not None, ("no worker process seen", proc.returncode, err)
    assert proc.returncode == 0, err
    res = json.loads(out)
    assert res["counts"] == {"runs": 3, "ok": 3, "failed": 0}
