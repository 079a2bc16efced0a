"""Exudyn half of the swing benchmark (cable-sim scenes/cantilever_swing.toml).

Scene: a 0.3 m cable, 0.02 x 0.02 m section, density 4200 kg/m^3, E = 4e8 Pa (nu = 0),
Kelvin-Voigt retardation time tau = 2 ms, gravity -9.81 m/s^2 along world z, clamped at the
origin along +x.  The clamp turns about the world y axis by
theta(t) = A 64 s^3 (1 - s)^3, s = t / T, A = pi/2, T = 1 s, and stays at 0 afterwards;
2 s are simulated with generalized-alpha (spectral radius 0.8), dt = 1e-3 s.

Model in Exudyn (ObjectANCFCable, the 3-D Bernoulli-Euler ANCF cable, nodes
NodePointSlope1 = position r and slope r'):
* stiffness EA, EI (I = b h^3 / 12 about the width axis y, which is the bending axis of the
  planar x-z motion); mass per length rho A (no rotary inertia in this element);
* damping: Exudyn's virtual work of damping is int(d_eps eps_dot d_eps + d_K K_dot d_K) dx, so
  cable-sim's Kelvin-Voigt S_d = tau D eps_dot becomes d_eps = tau E A, d_K = tau E I;
* gravity: LoadMassProportional on every element;
* clamp: six ObjectConnectorCoordinate constraints on node 0's displacement coordinates
  (Exudyn coordinates are displacements from the reference r = 0, r' = e_x): position 0 and
  slope R_y(theta) e_x - e_x = (cos theta - 1, 0, -sin theta), i.e. position and slope of
  node 0 follow the rotating frame exactly (index-3, position-level constraints, as in
  cable-sim's full clamp).  The two time-dependent offsets are symbolic user functions
  (evaluated in C++) by default, or Python user functions (drive="python");
* installed state: the static equilibrium under gravity at t = 0 (mbs.SolveStatic), set as
  the initial configuration (zero velocity), as cable-sim's run.simulate does;
* output: the top-fibre (z = +h/2) axial strain at the clamp, element 1, xi = 0,
  eps_top = eps + K_y h/2 with eps = |r'| - 1 and K = r' x r'' / |r'|^2 (Exudyn's material
  curvature; its y component is positive when the top fibre is stretched, e.g. sag under
  gravity).  The peak is the signed maximum over all steps (t = 0 included); the top fibre
  stays in tension all run, so it equals the max of |eps_top|.  Both measures are returned:
  the engineering fibre strain e (what cable-sim's default element, ancf_cable, records) and
  the Green-Lagrange eps_11 = e + e^2/2 (what ancf3243 and ancf3333 record).

Run as ``python exudyn_swing.py --serve``, it answers runs one JSON line at a time on
stdin/stdout (``bench_vs_exudyn.py`` keeps one such process beside its own, so the two codes'
runs interleave without either paying the other's imports); ``python exudyn_swing.py 3 12``
prints single runs.
"""

import json
import math
import os
import sys
import time

# before numpy: a threaded BLAS's idle workers would count in time.process_time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

LENGTH, WIDTH, HEIGHT = 0.3, 0.02, 0.02
DENSITY, YOUNGS, SHEAR = 4200.0, 4.0e8, 2.0e8
TAU = 2.0e-3
GRAVITY = -9.81
AMPLITUDE, SWING_TIME = math.pi / 2, 1.0
RHO_INF = 0.8


def theta(t):
    """Clamp angle about +y, rad (cable-sim's SwingProfile)."""
    s = t / SWING_TIME
    if s <= 0.0 or s >= 1.0:
        return 0.0
    return AMPLITUDE * 64.0 * s**3 * (1.0 - s) ** 3


def _import_exudyn():
    import exudyn as exu  # noqa: WPS433 (import inside: the module loads without exudyn)
    return exu


def build(n_elements, dt=1e-3, duration=2.0, drive="symbolic", linear_solver="auto",
          newton_tol=1e-7, modified_newton=True):
    """Build the Exudyn system; returns (SC, mbs, simulation settings, handles dict)."""
    exu = _import_exudyn()
    from exudyn.itemInterface import (
        LoadMassProportional,
        MarkerBodyMass,
        MarkerNodeCoordinate,
        NodePointGround,
        NodePointSlope1,
        ObjectANCFCable,
        ObjectConnectorCoordinate,
        SensorNode,
    )

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ne = int(n_elements)
    le = LENGTH / ne
    A = WIDTH * HEIGHT
    I = WIDTH * HEIGHT**3 / 12.0
    nodes = [mbs.AddNode(NodePointSlope1(referenceCoordinates=[i * le, 0.0, 0.0, 1.0, 0.0, 0.0]))
             for i in range(ne + 1)]
    elems = []
    for i in range(ne):
        o = mbs.AddObject(ObjectANCFCable(
            length=le, massPerLength=DENSITY * A, bendingStiffness=YOUNGS * I,
            axialStiffness=YOUNGS * A, bendingDamping=TAU * YOUNGS * I,
            axialDamping=TAU * YOUNGS * A, nodeNumbers=[nodes[i], nodes[i + 1]],
            visualization={"show": False, "radius": 0.0, "color": [-1.0, -1.0, -1.0, -1.0]}))
        elems.append(o)
        m = mbs.AddMarker(MarkerBodyMass(bodyNumber=o))
        mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[0.0, 0.0, GRAVITY]))

    nG = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mG = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))
    cons = []
    for c in range(6):
        mc = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
        cons.append(mbs.AddObject(ObjectConnectorCoordinate(
            markerNumbers=[mG, mc],
            visualization={"show": False, "drawSize": -1.0, "color": [-1.0, -1.0, -1.0, -1.0]})))

    keep = _add_drive(exu, mbs, cons[3], cons[5], drive) if drive != "symbolic" else None

    sens = [mbs.AddSensor(SensorNode(nodeNumber=nodes[k],
                                     outputVariableType=exu.OutputVariableType.Coordinates,
                                     storeInternal=True, writeToFile=False))
            for k in (0, 1)]
    mbs.Assemble()
    if drive == "symbolic":
        # symbolic user functions are set after Assemble (as Exudyn's examples do); the
        # returned objects hold the expression trees and must stay alive (kept in handles)
        keep = _add_drive(exu, mbs, cons[3], cons[5], drive)

    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = 0.5 * dt      # <= dt: every step is recorded
    ss.show.computationTime = False
    if linear_solver == "auto":
        linear_solver = "dense" if ne <= 4 else "sparse"   # measured cross-over
    ss.linearSolver.solverType = (exu.LinearSolverType.EXUdense if linear_solver == "dense"
                                  else exu.LinearSolverType.EigenSparse)
    ti = ss.timeIntegration
    ti.numberOfSteps = round(duration / dt)
    ti.endTime = duration
    ti.verboseMode = 0
    ti.adaptiveStep = False                       # fixed dt; a Newton failure is an error
    ti.generalizedAlpha.spectralRadius = RHO_INF
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.useNewmark = False
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = newton_tol
    ti.newton.useModifiedNewton = bool(modified_newton)   # Exudyn's default for this solver
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.newton.relativeTolerance = 1e-9   # 1e-10 is below its round-off floor at 96 elements
    handles = {"nodes": nodes, "elements": elems, "constraints": cons, "sensors": sens,
               "element_length": le, "keep": keep, "linear_solver": linear_solver}
    return SC, mbs, ss, handles


def _add_drive(exu, mbs, con_x, con_z, drive):
    """Time-dependent offsets of the slope constraints r'_x - 1 and r'_z."""
    k = AMPLITUDE * 64.0
    T = SWING_TIME
    if drive == "python":
        def off_x(mbs_, t, item, l_off):
            return math.cos(theta(t)) - 1.0

        def off_z(mbs_, t, item, l_off):
            return -math.sin(theta(t))

        mbs.SetObjectParameter(con_x, "offsetUserFunction", off_x)
        mbs.SetObjectParameter(con_z, "offsetUserFunction", off_z)
        return [(off_x, con_x, "offsetUserFunction"), (off_z, con_z, "offsetUserFunction")]
    if drive != "symbolic":
        raise ValueError(f"drive must be 'symbolic' or 'python', got {drive!r}")
    esym = exu.symbolic
    from exudyn.utilities import CreateSymbolicUserFunction

    def _th(t):
        s = t / T
        return esym.IfThenElse(t < T, k * s * s * s * (1.0 - s) * (1.0 - s) * (1.0 - s),
                               esym.Real(0.0))

    def off_x(mbs_, t, item, l_off):
        return esym.cos(_th(t)) - 1.0

    def off_z(mbs_, t, item, l_off):
        return -esym.sin(_th(t))

    fx = CreateSymbolicUserFunction(mbs, off_x, "offsetUserFunction", con_x)
    fz = CreateSymbolicUserFunction(mbs, off_z, "offsetUserFunction", con_z)
    mbs.SetObjectParameter(con_x, "offsetUserFunction", fx)
    mbs.SetObjectParameter(con_z, "offsetUserFunction", fz)
    return [(fx, con_x, "offsetUserFunction"), (fz, con_z, "offsetUserFunction")]


def clamp_top_strain(n0, n1, le):
    """Top-fibre strain at element 1, xi = 0, from node 0 and node 1 sensor rows.

    n0, n1: (n, 7) sensor data (t, 6 displacement coordinates).  Returns
    (t, eps_top engineering, eps axial, K_y, max slope error vs the drive)."""
    ref0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    ref1 = np.array([le, 0.0, 0.0, 1.0, 0.0, 0.0])
    q0, q1 = n0[:, 1:] + ref0, n1[:, 1:] + ref1
    r0, s0, r1, s1 = q0[:, :3], q0[:, 3:], q1[:, :3], q1[:, 3:]
    # r'' at x = 0 of the cubic Hermite interpolation (Exudyn's shape functions)
    rpp = (-6.0 * r0 - 4.0 * le * s0 + 6.0 * r1 - 2.0 * le * s1) / le**2
    K = np.cross(s0, rpp) / np.sum(s0 * s0, axis=1)[:, None]
    eps = np.linalg.norm(s0, axis=1) - 1.0
    t = n0[:, 0]
    th = np.array([theta(x) for x in t])
    drive_err = float(np.max(np.abs(s0 - np.stack([np.cos(th), 0 * th, -np.sin(th)], 1))))
    return t, eps + K[:, 1] * HEIGHT / 2, eps, K[:, 1], drive_err


def run_exudyn_swing(n_elements, dt=1e-3, duration=2.0, drive="symbolic", linear_solver="auto",
                     newton_tol=1e-7, modified_newton=True, history=False):
    """Build and run the swing scene in Exudyn.

    Returns dict(peak_strain, cpu_s, wall_s, steps, ...):
    * peak_strain: max over the run of the top-fibre engineering axial strain at the clamp;
    * peak_strain_gl: the same as Green-Lagrange e + e^2/2 (what cable-sim records);
    * t_peak: its time; static_strain: the value in the installed state (t = 0);
    * cpu_s / wall_s: process / wall time of the dynamic solve only; cpu_thread_s: the calling
      thread's CPU time of it (Exudyn runs single-threaded here; process time also counts
      numpy's OpenBLAS worker threads, which can spin during the first solve in a process:
      set OPENBLAS_NUM_THREADS=1 before numpy is imported, or make a warm-up call);
    * cpu_total_s / wall_total_s: the whole call (build, static solve, dynamic solve, output);
    * static_cpu_s: the static solve; steps, newton_iterations, drive_error (max |r'_0 - R e_x|);
    * history=True adds "t" and "strain" arrays.
    """
    exu = _import_exudyn()
    c0, w0 = time.process_time(), time.perf_counter()
    _sc, mbs, ss, hd = build(n_elements, dt, duration, drive, linear_solver, newton_tol,
                            modified_newton)
    cs = time.process_time()
    mbs.SolveStatic(ss)
    static_cpu = time.process_time() - cs
    q = mbs.systemData.GetODE2Coordinates()
    mbs.systemData.SetODE2Coordinates(q, exu.ConfigurationType.Initial)
    mbs.systemData.SetODE2Coordinates_t(0.0 * q, exu.ConfigurationType.Initial)
    lam = mbs.systemData.GetAECoordinates()
    mbs.systemData.SetAECoordinates(lam, exu.ConfigurationType.Initial)
    solver = exu.MainSolverImplicitSecondOrder()
    c1, w1, th1 = time.process_time(), time.perf_counter(), time.thread_time()
    ok = solver.SolveSystem(mbs, ss)
    cpu, wall = time.process_time() - c1, time.perf_counter() - w1
    cpu_thread = time.thread_time() - th1
    if not ok:
        raise RuntimeError(f"Exudyn time integration failed ({n_elements} elements, dt={dt})")
    newton = int(solver.it.newtonStepsCount)
    n0 = mbs.GetSensorStoredData(hd["sensors"][0])
    n1 = mbs.GetSensorStoredData(hd["sensors"][1])
    t, top, _eps, _k, drive_err = clamp_top_strain(n0, n1, hd["element_length"])
    expected = round(duration / dt) + 1
    if len(t) != expected or abs(t[-1] - duration) > 1e-9:
        raise RuntimeError(f"sensor rows {len(t)} (expected {expected}), last t {t[-1]}")
    steps = len(t) - 1                    # one sensor row per step, plus t = 0
    if steps != int(solver.it.currentStepIndex) - 1:   # Exudyn's index is the next step's
        raise RuntimeError(f"{steps} recorded steps but step index {solver.it.currentStepIndex}")
    i = int(np.argmax(top))
    out = {"peak_strain": float(top[i]), "peak_strain_gl": float(top[i] + 0.5 * top[i] ** 2),
           "t_peak": float(t[i]), "static_strain": float(top[0]), "cpu_s": cpu, "wall_s": wall,
           "cpu_thread_s": cpu_thread,
           "steps": steps, "newton_iterations": newton, "static_cpu_s": static_cpu,
           "drive_error": drive_err, "n_elements": int(n_elements), "dt": dt,
           "duration": duration, "drive": drive, "linear_solver": hd["linear_solver"],
           "exudyn_version": exu.__version__,
           "cpu_total_s": time.process_time() - c0, "wall_total_s": time.perf_counter() - w0}
    if history:
        out["t"], out["strain"] = t, top
    return out


def serve(stdin=sys.stdin, stdout=sys.stdout):
    """Answer ``run_exudyn_swing`` calls, one JSON object of its keyword arguments a line
    (``{"n_elements": 3}``), with one JSON line each: its result (without arrays), or
    ``{"error": "..."}``.  Ends at end of input."""
    for line in stdin:
        if not line.strip():
            continue
        try:
            out = run_exudyn_swing(**json.loads(line))
            out.pop("t", None), out.pop("strain", None)
        except Exception as exc:  # noqa: BLE001 - reported to the caller, which decides
            out = {"error": f"{type(exc).__name__}: {exc}"}
        stdout.write(json.dumps(out) + "\n")
        stdout.flush()


if __name__ == "__main__":
    if sys.argv[1:] == ["--serve"]:
        serve()
    else:
        for ne in [int(a) for a in sys.argv[1:]] or [3]:
            print(run_exudyn_swing(ne))
