"""The live face without ROS: sample timing, bad samples, jumps, gaps, state files.

References, per test: the offline job (``run_job``) on the same motion (the scene's quintic
sampled at 100 Hz, with its exact velocities): the live simulation follows a C1 spline
through the samples and counts the same cycles, so the damage agrees to about 1e-5 of the critical
point's (the two interpolants differ between samples; measured 1.1e-5 with regular stamps); the nominal sample
times for the clock filter; the counts of what the test injected; the batch rainflow count
for the counter's saved state (ASTM E1049-85 counting is history-exact, so a counter
restored mid-stream must end with the same cycles).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from cable_sim.fatigue.accumulator import DamageAccumulator
from cable_sim.fatigue.rainflow import count_cycles
from cable_sim.fatigue.sn import BasquinCurve
from cable_sim.fatigue.streaming import StreamingRainflow
from cable_sim.mechanics.trajectory import Trajectory
from cable_sim.runs.job import run_job
from cable_sim.runs.live import LiveSimulation, SampleClock
from cable_sim.runs.live import simulation
from cable_sim.scene import load_scene

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "paper_robot.toml"
OVERRIDES = ["trajectory.repeat=1"]
RATE = 100.0
RTOL = 1e-4
T0 = 1.0


@pytest.fixture(scope="module")
def motion():
    """Scene, sample times (from 0), positions (n, 1) and the offline damage per point."""
    scene = load_scene(SCENE, OVERRIDES)
    tr = scene.trajectory
    traj = Trajectory(tr.joints, np.array(tr.times), np.array(tr.positions), repeat=1)
    t = np.arange(int(round(traj.duration * RATE)) + 1) / RATE
    q = np.array([traj(x)[0] for x in t])
    v = np.array([traj(x)[1] for x in t])
    ref = run_job(load_scene(SCENE, OVERRIDES + ['solver.error_estimate="none"']),
                  trajectory_samples=(t, list(tr.joints), q, v))
    live = LiveSimulation(scene)
    names = live.point_names
    m = scene.fatigue.methods[0]
    expected = np.array([ref.summary["damage_per_repeat"][p][m] for p in names])
    return scene, t, q, expected


def _close(got, expected, rtol=RTOL):
    """Each point within ``rtol`` of its damage, or of the critical damage where a point
    sees little (the offline tests' bar)."""
    np.testing.assert_allclose(got, expected, rtol=rtol, atol=rtol * np.max(expected))


def _run(scene, feeds):
    live = LiveSimulation(scene)
    verdicts = [live.feed(*f) for f in feeds]
    live.flush()
    return live, verdicts


def _damage(live):
    return live.damage()[live.methods[0]]


def _feeds(t, q, stamps=None):
    stamps = t + T0 if stamps is None else stamps
    return [(s, ["joint_1"], q[i]) for i, s in enumerate(stamps)]


def test_regular_samples_give_the_offline_damage(motion):
    """Reference: run_job on the same samples."""
    scene, t, q, expected = motion
    live, verdicts = _run(scene, _feeds(t, q))
    assert set(verdicts) == {"accepted"}
    _close(_damage(live), expected)
    assert live.operating_time() == pytest.approx(t[-1], abs=scene.solver.dt)
    assert live.latest["tag"] is None and live.health.lost == 0


@pytest.mark.parametrize("case", ["jitter_3ms", "late_then_early", "zero_stamps_bursts"])
def test_jittered_times_neither_fail_the_solver_nor_change_the_damage(motion, case):
    """Reference: run_job on the nominal times; the issue's cases: stamps at send time
    (uniform jitter of 3 ms; one sample 12 ms late, the next 0.19 ms after it) and receive
    times of unstamped samples with a stall of 100 ms and a burst."""
    scene, t, q, expected = motion
    rng = np.random.default_rng(3)
    stamps = t + T0
    feeds = None
    if case == "jitter_3ms":
        stamps = stamps + rng.uniform(0.0, 0.003, len(t))
    elif case == "late_then_early":
        stamps = stamps.copy()
        stamps[200] += 0.012
        stamps[201] = stamps[200] + 0.00019
    else:
        recv = t + 1.8e9 + rng.exponential(0.002, len(t))
        recv[100:110] = recv[110]
        recv = np.maximum.accumulate(recv)
        feeds = [(None, ["joint_1"], q[i], recv[i]) for i in range(len(t))]
    live, _ = _run(scene, feeds or _feeds(t, q, stamps))
    h = live.health
    assert h.restart_count == 0 and sum(h.rejected.values()) == 0, (h.restarts, h.rejected)
    _close(_damage(live), expected)


def test_the_clock_filter_recovers_nominal_times_and_counts_losses():
    """Reference: the nominal times k / 500 Hz and the samples the test dropped."""
    rng = np.random.default_rng(7)
    n = 5000
    t = np.arange(n) / 500.0
    keep = rng.random(n) > 0.08
    keep[:3] = keep[-1] = True  # a loss after the last sample cannot be seen
    stamps = t + rng.uniform(0, 2e-4, n)  # a real-time controller's jitter
    clock = SampleClock(0.5)
    taus = []
    for s in stamps[keep]:
        p = clock.propose(s)
        assert p.kind == "ok"
        clock.arrived()
        clock.commit(p)
        if p.prev_tau is not None:  # the previous sample followed a loss after all
            taus[-1] = p.prev_tau
        taus.append(p.tau)
    taus = np.array(taus)
    assert np.all(np.diff(taus) > 0)
    assert np.max(np.abs(taus[100:] - t[keep][100:])) < 1e-3
    assert clock.lost == int((~keep).sum())
    assert clock.period == pytest.approx(0.002, rel=1e-3)


@pytest.mark.parametrize("case, kind", [("back_100s", "clock_jump"), ("stamp_2e31", "gap"),
                                        ("unstamped_among_stamped", None)])
def test_one_bad_stamp_is_an_outlier_and_the_next_sample_goes_on(motion, case, kind):
    """Reference: the issue's cases; the offline damage (the motion is the same)."""
    scene, t, q, expected = motion
    feeds = [(s, ["joint_1"], q[i], 1.8e9 + s) for i, s in enumerate(t + T0)]
    k = 150
    if case == "back_100s":
        feeds[k] = (feeds[k][0] - 100.0, *feeds[k][1:])
    elif case == "stamp_2e31":
        feeds[k] = (2.0**31 - 1, *feeds[k][1:])
    else:  # the stamp rule: previous stamp + the receive interval
        feeds[k] = (None, *feeds[k][1:])
    live, verdicts = _run(scene, feeds)
    h = live.health
    if kind:
        assert verdicts[k] == "pending" and verdicts[k + 1] == "accepted"
        assert h.rejected[kind] == 1
    assert h.restart_count == 0 and h.lost == 0
    _close(_damage(live), expected)


def test_a_real_clock_jump_restarts_once_and_keeps_the_damage(motion):
    """Reference: the offline damage of one pass; a looped recording plays the same motion
    twice (stamps start again), so the damage is twice that of one pass."""
    scene, t, q, expected = motion
    live, verdicts = _run(scene, _feeds(t, q) + _feeds(t, q))
    h = live.health
    assert h.restarts["clock_jump"] == 1 and h.restart_count == 1
    assert verdicts.count("pending") == 1 and verdicts.count("restarted") == 1
    _close(_damage(live), 2 * expected, 3 * RTOL)
    assert live.operating_time() == pytest.approx(2 * t[-1], abs=2 * scene.solver.dt)


def test_a_gap_is_idle_time_not_operating_time(motion):
    """Reference: the accepted motion's duration (two segments) and the gap's length."""
    scene, t, q, _ = motion
    stop = 200
    stamps = t + T0
    stamps[stop + 1:] += 10.0
    live, _ = _run(scene, _feeds(t, q, stamps))
    h = live.health
    assert h.restarts["gap"] == 1
    motion_s = (t[stop] - t[0]) + (t[-1] - t[stop + 1])
    assert live.operating_time() == pytest.approx(motion_s, abs=scene.solver.dt)
    assert live.idle_s == pytest.approx(10.0 + 1 / RATE, abs=1e-9)
    rep = live.report()
    assert rep["predicted_life_s"] == pytest.approx(1 / (_damage(live).max() / motion_s),
                                                    rel=1e-3)


@pytest.mark.parametrize("bad, kind", [(1e300, "position_limit"), (50.0, "velocity_limit"),
                                       (math.nan, "nan"), (math.inf, "nan")])
def test_a_wild_position_is_rejected_counted_and_never_reaches_the_damage(motion, bad, kind):
    """Reference: the offline damage of the motion without the bad sample (its neighbours
    bridge it); the robot's velocity limit (3 rad/s) and the absolute bounds."""
    scene, t, q, expected = motion
    feeds = _feeds(t, q)
    feeds[150] = (feeds[150][0], ["joint_1"], [bad])
    live, _ = _run(scene, feeds)
    h = live.health
    assert h.rejected[kind] == 1 and h.restart_count == 0
    d = _damage(live)
    assert np.all(np.isfinite(d))
    _close(d, expected)


def test_a_real_jump_in_pose_restarts_the_cable(motion):
    """Reference: the brief: a sample beyond a limit is held; when the next one follows
    it, the pose really jumped (a driver restarted elsewhere) and the cable restarts."""
    scene, t, q, _ = motion
    q2 = q.copy()
    q2[150:] += 0.5
    live, verdicts = _run(scene, _feeds(t, q2))
    assert verdicts[150] == "pending" and verdicts[151] == "restarted"
    assert live.health.restarts["position_jump"] == 1
    assert np.all(np.isfinite(_damage(live)))


def test_an_acceleration_limit_rejects_a_kink(motion):
    """Reference: a bump of 5 mrad between samples 10 ms apart: finite-difference
    acceleration 0.005 / 0.01^2 = 50 rad/s^2, beyond 1.25 x 20; the motion's own is 2."""
    scene, t, q, _ = motion
    q2 = q.copy()
    q2[150] += 0.005
    live = LiveSimulation(scene, acceleration_limit=20.0)
    for f in _feeds(t, q2):
        live.feed(*f)
    assert live.health.rejected["acceleration_limit"] >= 1
    clean = LiveSimulation(scene, acceleration_limit=20.0)
    for f in _feeds(t, q):
        clean.feed(*f)
    assert sum(clean.health.rejected.values()) == 0


def test_a_diverged_state_restarts_and_is_not_counted(motion, monkeypatch):
    """Reference: STRAIN_GUARD: a state with a non-finite strain is a model failure."""
    scene, t, q, _ = motion
    live = LiveSimulation(scene)
    for f in _feeds(t[:100], q[:100]):
        live.feed(*f)
    before = _damage(live).copy()
    original = live.sim.stepper.step
    compiled = simulation.advance
    assert live._program is not None  # the compiled loop steps this scene

    def poisoned(state, dt):
        st = original(state, dt)
        st.q = st.q.copy()
        st.q[5] = math.inf
        return st

    def poisoned_loop(stepper, program, state, dt, n):
        state, (T, Q, V, L, FC) = compiled(stepper, program, state, dt, n)
        Q = Q.copy()
        Q[:, 5] = math.inf
        return state, (T, Q, V, L, FC)
    monkeypatch.setattr(live.sim.stepper, "step", poisoned)
    monkeypatch.setattr(simulation, "advance", poisoned_loop)
    live.feed(T0 + t[100], ["joint_1"], q[100])
    live.feed(T0 + t[101], ["joint_1"], q[101])
    monkeypatch.setattr(live.sim.stepper, "step", original)
    monkeypatch.setattr(simulation, "advance", compiled)
    for f in _feeds(t[102:200], q[102:200]):
        live.feed(*f)
    assert live.health.restarts["model_guard"] == 1
    d = _damage(live)
    assert np.all(np.isfinite(d)) and np.all(d >= before)


def test_state_round_trip_resumes_the_count_exactly(motion):
    """Reference: one uninterrupted run: a run stopped at 2 s whose state (damage, residue,
    times) goes into a new simulation ends with the same damage, to the interpolation."""
    scene, t, q, expected = motion
    first = LiveSimulation(scene)
    for f in _feeds(t[:201], q[:201]):
        first.feed(*f)
    first.flush()
    state = first.get_state()
    second = LiveSimulation(scene)
    second.set_state(state)
    assert second.operating_time() == first.operating_time()
    for f in _feeds(t[200:], q[200:]):
        second.feed(*f)
    second.flush()
    _close(_damage(second), expected, 5e-3)
    second.reset_damage()
    assert np.all(_damage(second) == 0) and second.operating_time() == 0


def test_a_state_of_another_cable_is_refused(motion):
    """Reference: the fingerprint covers [cable] and the points."""
    scene, *_ = motion
    state = LiveSimulation(scene).get_state()
    other = LiveSimulation(load_scene(SCENE, OVERRIDES + ["cable.youngs_modulus=5e8"]))
    with pytest.raises(ValueError, match="another cable"):
        other.set_state(state)
    more = LiveSimulation(load_scene(SCENE, OVERRIDES + ["cable.elements=4"]))
    with pytest.raises(ValueError, match="points"):
        more.set_state(state)


def test_streaming_counter_state_round_trip():
    """Reference: count_cycles of the whole history (ASTM E1049-85 5.4.4)."""
    rng = np.random.default_rng(11)
    x = rng.normal(size=(3000, 2))
    a = StreamingRainflow(2)
    a.push(x[:1234])
    b = StreamingRainflow.from_state(a.get_state())
    b.push(x[1234:])
    for j in range(2):
        np.testing.assert_array_equal(b.cycles(j), count_cycles(x[:, j]))


def test_accumulator_state_and_the_damage_guard():
    """Reference: a fresh accumulator fed the same history; a stress beyond the curve's
    range (infinite damage) is refused, nothing banked."""
    curve = BasquinCurve(11.0, 90e6, 1e7)
    rng = np.random.default_rng(2)
    x = rng.normal(scale=50e6, size=(500, 3))
    a = DamageAccumulator(3, curve, ["none"])
    a.push(x[:200])
    b = DamageAccumulator(3, curve, ["none"])
    b.set_state(a.get_state())
    b.push(x[200:])
    ref = DamageAccumulator(3, curve, ["none"])
    ref.push(x)
    np.testing.assert_allclose(b.damage()["none"], ref.damage()["none"], rtol=1e-12)
    before = b.damage()["none"].copy()
    with pytest.raises(ValueError, match="non-finite damage"):
        b.push(np.array([[1e300, 0, 0], [-1e300, 0, 0], [1e300, 0, 0]]))
    with pytest.raises(ValueError):
        b.push(np.array([[math.nan, 0, 0]]))
    assert np.all(b.damage()["none"] == before)  # all or nothing


def test_a_massless_joint_the_samples_leave_out_is_held_as_offline(motion, tmp_path):
    """Reference: the offline rule (runs.dresspack.held_joints): a joint whose links carry
    no mass, absent from the samples, is held at its installation value; the same damage
    as the scene without it (the tool link carries nothing)."""
    scene, t, q, _ = motion
    text = SCENE.read_text() + (
        '\n[[links]]\nname = "tool"\nparent = "arm"\njoint = "joint_tool"\n'
        'type = "revolute"\norigin = [0.5, 0.0, 0.0]\naxis = [1.0, 0.0, 0.0]\n')
    (tmp_path / "tool.toml").write_text(text)
    with_tool = LiveSimulation(load_scene(tmp_path / "tool.toml", OVERRIDES))
    plain = LiveSimulation(scene)
    for f in _feeds(t[:150], q[:150]):
        with_tool.feed(*f)
        plain.feed(*f)
    assert sum(with_tool.health.rejected.values()) == 0
    np.testing.assert_allclose(_damage(with_tool), _damage(plain), rtol=1e-9, atol=1e-30)


def test_a_solver_failure_counts_the_steps_before_it(motion, monkeypatch):
    """A compiled batch that fails part-way (its SolverError carries the steps done) counts
    those steps as operating time and damage, then restarts once; nothing already
    simulated is lost."""
    from cable_sim.solvers.errors import SolverError
    scene, t, q, _ = motion
    live = LiveSimulation(scene)
    for f in _feeds(t[:100], q[:100]):
        live.feed(*f)
    compiled = simulation.advance
    seen = {}

    def fails_after_three(stepper, program, state, dt, n):
        done, block = compiled(stepper, program, state, dt, min(n, 3))
        seen["steps"] = len(block[0])
        exc = SolverError(f"step halved to nothing at t = {done.t:.6g} s")
        exc.partial = (done, block)
        raise exc
    steps, operating = live.health.steps, live.operating_time()
    monkeypatch.setattr(simulation, "advance", fails_after_three)
    live.feed(T0 + t[100], ["joint_1"], q[100])
    monkeypatch.setattr(simulation, "advance", compiled)
    assert live.health.restarts["solver_failure"] == 1 and "halved" in live.health.last_error
    assert seen["steps"] == 3 and live.health.steps == steps + 3
    assert live.operating_time() == pytest.approx(operating + 3 * live.dt)
    for f in _feeds(t[101:200], q[101:200]):
        live.feed(*f)
    assert np.all(np.isfinite(_damage(live)))
