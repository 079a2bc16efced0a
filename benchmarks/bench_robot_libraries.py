"""What robotics libraries would earn over the hand-written URDF path (issue 15).

Compares, on the KUKA KR 16-2 of scenes/robots, forward kinematics and inverse dynamics of
``cable_sim.mechanics.robot`` with Pinocchio (``pip install pin``), and URDF parsing with
yourdfpy; prints the largest differences and the time per call.  Each library is used
when it is importable (Pinocchio is not a dependency: run this with it installed, e.g.
``python -m venv /tmp/pin && /tmp/pin/bin/pip install pin numpy scipy numba`` and
``PYTHONPATH=. /tmp/pin/bin/python benchmarks/bench_robot_libraries.py``).
"""

import time
from pathlib import Path

import numpy as np

from cable_sim.mechanics.urdf import load_urdf

URDF = Path(__file__).resolve().parents[1] / "scenes/robots/kuka_kr16_support/urdf/kr16_2.urdf"
G = np.array([0.0, 0.0, -9.81])


def timed(fn, n=2000):
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def main():
    robot = load_urdf(URDF)
    names = robot.joint_names
    rng = np.random.default_rng(0)
    q, qd, qdd = (rng.uniform(-1, 1, len(names)) for _ in range(3))
    qm, qdm, qddm = (dict(zip(names, x)) for x in (q, qd, qdd))
    states = robot.forward(qm, qdm, qddm)
    tau = robot.joint_torques(states, G)
    print(f"hand-written: forward {timed(lambda: robot.forward(qm, qdm, qddm)):.1f} us, "
          f"inverse dynamics {timed(lambda: robot.joint_torques(robot.forward(qm, qdm, qddm), G)):.1f} us")
    try:
        import pinocchio as pin
    except ImportError:
        print("pinocchio: not installed")
    else:
        model = pin.buildModelFromUrdf(str(URDF))
        data = model.createData()
        model.gravity.linear = G
        idx = [model.getJointId(n) - 1 for n in names]
        qp = np.zeros(model.nq)
        vp, ap = np.zeros(model.nv), np.zeros(model.nv)
        qp[idx], vp[idx], ap[idx] = q, qd, qdd
        pin.forwardKinematics(model, data, qp)
        err = max(np.abs(data.oMi[model.getJointId(robot.links[link].joint)].translation
                         - states[link].p).max() for link in robot.joints.values())
        tp = pin.rnea(model, data, qp, vp, ap)
        terr = max(abs(tp[idx[j]] - tau[n][2]) for j, n in enumerate(names))
        print(f"pinocchio {pin.__version__}: positions differ by {err:.2e} m, drive torques by "
              f"{terr:.2e} N m; forward {timed(lambda: pin.forwardKinematics(model, data, qp, vp, ap)):.1f} us, "
              f"rnea {timed(lambda: pin.rnea(model, data, qp, vp, ap)):.1f} us")
    try:
        import yourdfpy
    except ImportError:
        print("yourdfpy: not installed")
    else:
        t0 = time.perf_counter()
        u = yourdfpy.URDF.load(str(URDF), load_meshes=False, build_scene_graph=False)
        t1 = time.perf_counter()
        load_urdf(URDF)
        t2 = time.perf_counter()
        lim = {j.name: (j.limit.lower, j.limit.upper, j.limit.velocity)
               for j in u.robot.joints if j.limit is not None}
        same = all(np.isclose(lim[n][2], robot.links[robot.joints[n]].velocity_limit) for n in names)
        print(f"yourdfpy: parse {1e3 * (t1 - t0):.2f} ms (hand-written {1e3 * (t2 - t1):.2f} ms); "
              f"limits identical: {same}")


if __name__ == "__main__":
    main()
