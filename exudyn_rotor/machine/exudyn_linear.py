"""Fast Exudyn start engine: the start's linear structure (:class:`.engines.Structure`, the
NumPy assembly plus the load DOF) as ONE ``ObjectGenericODE2`` on one ``NodeGenericODE2``
with sparse matrices, the machine in a PreStep user function (the same staggered scheme as
the other engines, see :mod:`.engines`). Each step the PreStep function reads the state,
advances the flux linkages, rescales Omega G (and Omega K_circ) and sets the force vector of
the step. M, K and C0 are constant in the main object; Omega G is one constant triplet
pattern (in the main object's damping when C0 = 0, else on its own massless
ObjectGenericODE2 on the node), rescaled inside Exudyn by ``MatrixContainer``'s factor, as
is Omega K_circ (own object); this replaces rebuilding C0 + Omega G every step (measured:
the rebuild was ~1/3 of the PreStep's cost). Modified Newton keeps its Jacobian (the change
of Omega G over a start is ~Omega h relative to M / h^2, so it still contracts).
"""
from __future__ import annotations

import time

import numpy as np

from ..exudyn_build.settings import default_simulation_settings
from .core import (
    Drive,
    StartResult,
    StartSpec,
    Stepper,
    Structure,
    finish_result,
    progress_bar,
    spin_roundoff_tolerance,
)


def _container(A: np.ndarray, factor: float = 1.0):
    """(MatrixContainer of factor * A, its (nnz, 3) triplets); one explicit zero if A == 0."""
    import exudyn as exu
    r, c = np.nonzero(A)
    if len(r) == 0:
        r, c = np.array([0]), np.array([0])
    trip = np.column_stack([r, c, A[r, c]]).astype(float)
    mc = exu.MatrixContainer()
    mc.SetWithSparseMatrixCSR(A.shape[0], A.shape[1], trip, useDenseMatrix=False, factor=float(factor))
    return mc, trip


class ScaledPattern:
    """Omega * A on an ObjectGenericODE2 parameter (``name``): one constant triplet pattern
    rescaled inside Exudyn each step (``set(mbs, omega)``)."""

    def __init__(self, A: np.ndarray, name: str, obj: int | None = None):
        import exudyn as exu
        self.n = A.shape[0]
        self.name, self.obj = name, obj
        self.mc0, self.trip = _container(A, 0.0)
        self.mc = exu.MatrixContainer()

    def set(self, mbs, omega: float) -> None:
        self.mc.SetWithSparseMatrixCSR(self.n, self.n, self.trip, False, omega)
        mbs.SetObjectParameter(self.obj, self.name, self.mc)


def run_exudyn_linear(st: Structure, drive: Drive, spec: StartSpec, progress: bool = True,
                      newton_tol: float = 1e-8) -> StartResult:
    """Start of the linear structure ``st`` in Exudyn (sparse, one generic ODE2 object)."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    h = spec.dt
    N = spec.n_steps()
    k_save = max(1, int(spec.save_every))
    n = st.M.shape[0]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nd = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=n, referenceCoordinates=[0.0] * n,
                                        initialCoordinates=[0.0] * n, initialCoordinates_t=[0.0] * n))
    stp = Stepper(st, drive, h)
    f0 = stp.initial_force(np.zeros(n))
    empty = exu.MatrixContainer()
    empty.Initialize(n, n, useDenseMatrix=False)
    has_c0 = bool(np.any(st.C0))
    G_pat = ScaledPattern(st.G, "dampingMatrix") if np.any(st.G) else None
    Kc_pat = ScaledPattern(st.Kc, "stiffnessMatrix") if np.any(st.Kc) else None
    main = {"massMatrix": _container(st.M)[0], "stiffnessMatrix": _container(st.K)[0],
            "dampingMatrix": _container(st.C0)[0] if has_c0 else (G_pat.mc0 if G_pat else empty)}
    obj = mbs.AddObject(ii.ObjectGenericODE2(
        nodeNumbers=[nd], **main, forceVector=list(f0), visualization=ii.VObjectGenericODE2(show=False)))
    for pat, in_main in ((G_pat, not has_c0), (Kc_pat, False)):
        if pat is None:
            continue
        if in_main:
            pat.obj = obj
            continue
        mats = {"massMatrix": empty, "stiffnessMatrix": empty, "dampingMatrix": empty, pat.name: pat.mc0}
        pat.obj = mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[nd], **mats,
                                                     visualization=ii.VObjectGenericODE2(show=False)))
    scaled = [p_ for p_ in (G_pat, Kc_pat) if p_ is not None]
    # q, q' recorded by Exudyn's sensors (C++), the machine's states by the PreStep function
    sens = [mbs.AddSensor(ii.SensorNode(nodeNumber=nd, storeInternal=True, writeToFile=False,
                                        outputVariableType=ov))
            for ov in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)]
    mbs.Assemble()
    sd = mbs.systemData
    lam_rec, te_rec = [], []         # the machine's states at the saved steps (lists: cheap)
    bar = progress_bar(N, "start (exudyn-linear)", progress)
    ws, ld, wt = st.w_speed, st.load_dof, st.w_torque
    get_v, set_param, advance, torque_now = sd.GetODE2Coordinates_t, mbs.SetObjectParameter, \
        stp.fast_advance(), stp.torque_now
    ws_dot, multiply, keep_lam, keep_te = ws.dot, np.multiply, lam_rec.append, te_rec.append
    fbuf = np.zeros(n)
    # the rescaled patterns as (set triplets, triplets, container, object, parameter)
    rescale = [(p_.mc.SetWithSparseMatrixCSR, p_.trip, p_.mc, p_.obj, p_.name) for p_ in scaled]
    i_step = 0

    def pre_step(mbs_, t):
        # lean: it runs once per step (bound methods, one force buffer: Exudyn copies it)
        nonlocal i_step
        v = get_v()
        om0 = float(ws_dot(v))
        if i_step % k_save == 0:
            keep_lam(stp.lam)
            keep_te(torque_now(om0))
        om1, Te1, TL1 = advance(t, om0, float(v[ld]) if ld is not None else om0)
        multiply(wt, Te1, out=fbuf)
        if ld is not None:
            fbuf[ld] -= TL1
        for set_trip, trip, mc, o, name in rescale:
            set_trip(n, n, trip, False, om1)
            set_param(o, name, mc)
        set_param(obj, "forceVector", fbuf)
        i_step += 1
        if bar is not None and i_step % 500 == 0:
            bar.update(500)
        return True

    mbs.SetPreStepUserFunction(pre_step)
    s = default_simulation_settings(N * h, h, integrator="trapezoidal", newton_tol=newton_tol)
    s.timeIntegration.numberOfSteps = N       # trapezoidal Newmark, as the NumPy engine
    s.timeIntegration.newton.absoluteTolerance = spin_roundoff_tolerance(st.K, st.e, drive, N * h,
                                                                         max(newton_tol, 1e-6))
    s.timeIntegration.generalizedAlpha.computeInitialAccelerations = True
    s.solution.sensors.writePeriod = h * k_save
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    ok = solver.SolveSystem(mbs, s)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.update(N - bar.n); bar.close()
    if not ok:
        raise RuntimeError(f"Exudyn start (linear) stopped at t = {solver.it.currentTime:.6g} s: "
                           f"{solver.GetErrorString()}; try a smaller --dt")
    keep_lam(stp.lam)                                          # the final state
    keep_te(torque_now(float(ws @ np.asarray(sd.GetODE2Coordinates_t()))))
    LAM, TE = np.array(lam_rec, float).reshape(-1, 4), np.array(te_rec, float)
    dq = np.asarray(mbs.GetSensorStoredData(sens[0]))
    dv = np.asarray(mbs.GetSensorStoredData(sens[1]))
    j = len(te_rec)
    t_mach = np.r_[np.arange(0, N, k_save), N][:j] * h       # when the machine states were kept
    if len(dq) != j or np.max(np.abs(dq[:, 0] - t_mach)) > 1e-3 * h:
        raise RuntimeError(f"sensor samples ({len(dq)}) do not match the machine's ({j}); use --save-every 1")
    T, Q, V = dq[:, 0], dq[:, 1:], dv[:, 1:]
    return finish_result(st, T, Q, V, LAM[:j], TE[:j], "exudyn-linear", N, wall, h,
                         meta={"newton_iterations": int(solver.it.newtonStepsCount),
                               "jacobians": int(solver.it.newtonJacobiCount)})
