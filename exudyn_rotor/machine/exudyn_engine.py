"""The machine inside Exudyn: the rotor of :func:`exudyn_rotor.build_exudyn` driven by the
fifth-order machine through a PreStep user function (see :mod:`.engines` for why).

Only the PUBLIC handles of the build are used (``ex.mbs``, ``ex.nodes``, ``ex.system``,
``ex.axis_connectors``, ``ex.T`` and ``ex.ode2_index`` after ``finalize_mapping``,
``ex.set_spin_speed``). What is added:

* the run-up's :class:`~exudyn_rotor.runup.exudyn_full.OmegaDotObject` (without the
  Omega' term): its force vector carries each armature node's length share of the air-gap
  torque on the node's spin coordinate c, and its stiffness, updated once per step, makes
  every torque reaching a rigid body act about the body's own axis, as in the linear
  equations of the NumPy engine: the torques on c only (drive, the FE shaft's torsion, the
  load coupling) and the connectors' moments, which Exudyn's RigidBodySpringDamper turns with
  marker 0's frame (``ex.axis_connectors``,
  :func:`~exudyn_rotor.runup.exudyn_full.axis_torque_correction`; the end bars, one
  connector per bar by default, with
  :func:`~exudyn_rotor.runup.exudyn_full.bar_axis_torque_correction`). Without it a body got
  its start torque times a tilt (its own, or relative to its neighbour) as a lateral
  moment. Measured (a DOL start from a static lateral deflection, 0.1 s, bundled rotor,
  tests/test_start_coupled.py), exudyn vs numpy, largest lateral difference / largest
  lateral motion: 7.3e-5 uncorrected, 2.7e-5 with the bodies' own term only, 2.8e-6 with
  both at dt 1e-4 (1.5e-6 at 5e-5: the one-step lag of the extrapolated torques), 2.69e-6
  with the bars' correction too (= the summed ``bars="ring"`` form; per-bar vs ring
  1.9e-7 -> 1.1e-9, with 30x ring inertia 1.4e-5 -> 2.9e-9); speed, air-gap and coupling
  torques unchanged (4e-9, 2e-10, 3e-9);
* in :func:`run_exudyn` (:func:`sparse_shaft`): the shaft's FE matrices as sparse
  containers and its Omega G as one rescaled sparse pattern, as in the run-up's full
  model (measured: 1.6x (per-bar) .. 1.9x (ring) the steps per second of the dense shaft,
  the same results to the digits of the tests: exudyn vs numpy 2.69e-6 lateral, 3.8e-9
  speed);
* with a load: a one-coordinate ``NodeGenericODE2`` (the load angle) and an
  ``ObjectGenericODE2`` over [the coupling node, the load node] holding the load inertia,
  the coupling spring-damper between the node's spin angle c and the load angle, and the
  load torque as its force vector.

:func:`add_machine` does this to a user's own ``ex`` (before ``mbs.Assemble()``) and
returns an :class:`ExudynMachine`; after ``mbs.Assemble()`` and ``finalize_mapping(ex)``,
:func:`install` sets its PreStep function (or the user calls the returned recorder from
their own PreStep function).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..model.schema import dof_index
from ..exudyn_build.settings import default_simulation_settings
from .core import (
    Drive,
    StartResult,
    StartSpec,
    Stepper,
    Structure,
    armature_weights,
    finish_result,
    progress_bar,
    spin_roundoff_tolerance,
)

#: index of the spin angle c in a NodeRigidBodyRxyz's coordinates [X, Y, Z, a, b, c]
_C = 5


@dataclass
class ExudynMachine:
    ex: object
    drive: Drive
    weights: dict
    acc: object                # the OmegaDotObject: drive torques and the own-axis stiffness
    torque_index: np.ndarray   # its force-vector index of each armature node's c (weights' order)
    load: object = None
    load_node: int | None = None
    load_object: int | None = None
    stepper: Stepper | None = None
    record: dict = field(default_factory=dict)
    shaft_damping: object = None   # a SparsePattern of the shaft's Omega G (+ D_extra), see sparse_shaft

    def structure(self) -> Structure:
        """The paper-coordinate bookkeeping (spin vector, weights, inertia) of the stepper."""
        from .core import structure_from_model
        return structure_from_model(self.ex.model, system=self.ex.system, load=self.load)


def add_machine(ex, drive: Drive, load=None) -> ExudynMachine:
    """Add the machine's torque loads (on the run-up's OmegaDotObject, which also makes every
    torque act about its body's own axis; see the module docstring) and the load inertia to an
    unassembled ``ex``."""
    import exudyn.itemInterface as ii

    from ..runup.exudyn_full import OmegaDotObject
    mbs = ex.mbs
    w = armature_weights(ex.model)
    acc = OmegaDotObject(ex, term=False)
    em = ExudynMachine(ex=ex, drive=drive, weights=w, acc=acc,
                       torque_index=acc.local([dof_index(nd, "phi") for nd in w]), load=load)
    if load is not None:
        em.load_node = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0],
                                                      initialCoordinates=[0.0], initialCoordinates_t=[0.0]))
        Mz = np.zeros((7, 7)); Mz[6, 6] = load.inertia
        Kc = np.zeros((7, 7)); Cc = np.zeros((7, 7))
        for A, k in ((Kc, load.stiffness), (Cc, load.damping)):
            A[_C, _C] = A[6, 6] = k
            A[_C, 6] = A[6, _C] = -k
        em.load_object = mbs.AddObject(ii.ObjectGenericODE2(
            name="motor_load", nodeNumbers=[ex.nodes[load.node], em.load_node], massMatrix=Mz,
            stiffnessMatrix=Kc, dampingMatrix=Cc, forceVector=[0.0] * 7,
            visualization=ii.VObjectGenericODE2(show=False)))
    return em


def sparse_shaft(em: ExudynMachine) -> None:
    """Before ``mbs.Assemble()``: the shaft's banded FE matrices as sparse containers and
    its damping Omega G (+ extra shaft damping) as one constant sparse pattern rescaled
    per step, as the run-up's full model has them (Exudyn's residual and mass-matrix
    assembly then cost O(nnz) instead of O(n^2) per step; the per-step damping update
    hands Exudyn triplets instead of a dense matrix)."""
    from ..runup.exudyn_linear import SparsePattern, matrix_container
    ex = em.ex
    D_extra = ex.D_shaft_extra_ex if ex.D_shaft_extra_ex is not None else np.zeros_like(ex.G_shaft_ex)
    em.shaft_damping = SparsePattern(D_extra, ex.G_shaft_ex)
    ex.mbs.SetObjectParameter(ex.shaft_object, "massMatrix", matrix_container(ex.M_shaft_ex))
    ex.mbs.SetObjectParameter(ex.shaft_object, "stiffnessMatrix", matrix_container(ex.K_shaft_ex))
    ex.mbs.SetObjectParameter(ex.shaft_object, "dampingMatrix", em.shaft_damping.container(ex.omega))


class _Recorder:
    """The PreStep function of a start: reads the multibody state, advances the machine,
    sets the loads, keeps every k-th state (see :meth:`ExudynMachine.install`)."""

    def __init__(self, em: ExudynMachine, h: float, n_steps: int, save_every: int = 1, bar=None):
        ex, mbs = em.ex, em.ex.mbs
        self.em, self.h, self.k, self.bar = em, h, max(1, int(save_every)), bar
        self.st = em.structure()
        self.stp = Stepper(self.st, em.drive, h)
        self.sd = mbs.systemData
        self.n_r = self.st.n_rotor
        self.perm = np.argmax(ex.T, axis=1)
        self.i_load = int(mbs.GetNodeODE2Index(em.load_node)) if em.load is not None else None
        em.acc.finalize(ex)
        self.update_axes = em.acc.updater(mbs, self.sd)
        self.torque_dofs = np.array([dof_index(nd, "phi") for nd in em.weights], dtype=int)
        self.force = np.zeros(em.acc.n)
        ns = n_steps // self.k + 2
        n = self.st.M.shape[0]
        self.T = np.zeros(ns); self.Q = np.zeros((ns, n)); self.V = np.zeros((ns, n))
        self.LAM = np.zeros((ns, 4)); self.TE = np.zeros(ns)
        self.i = 0
        self.j = 0
        self.circ = ex.extra_object is not None and bool(np.any(ex.K_circ_ex))

    def paper(self, x):
        x = np.asarray(x)
        out = np.empty(self.st.M.shape[0])
        out[:self.n_r] = x[self.perm]
        if self.i_load is not None:
            out[self.n_r] = x[self.i_load]
        return out

    def apply(self, om, f):
        em = self.em
        if em.shaft_damping is None:
            em.ex.set_spin_speed(om)
        else:                   # set_spin_speed with the sparse shaft (see sparse_shaft)
            ex = em.ex
            ex.mbs.SetObjectParameter(ex.shaft_object, "dampingMatrix", em.shaft_damping.container(om))
            if self.circ:
                ex.mbs.SetObjectParameter(ex.extra_object, "stiffnessMatrix",
                                          ex.extra_stiffness_ex + om * ex.K_circ_ex)
            ex.omega = float(om)
        self.force[em.torque_index] = f[self.torque_dofs]
        em.acc.set_force(em.ex.mbs, self.force)
        if em.load is not None:
            fv = [0.0] * 7
            fv[6] = float(f[self.n_r])
            em.ex.mbs.SetObjectParameter(em.load_object, "forceVector", fv)

    def store(self, t):
        v = self.paper(self.sd.GetODE2Coordinates_t())
        j = self.j
        self.T[j], self.Q[j], self.V[j], self.LAM[j] = t, self.paper(self.sd.GetODE2Coordinates()), v, self.stp.lam
        self.TE[j] = self.stp.torque_now(float(self.st.w_speed @ v))
        self.j = j + 1
        return v

    def __call__(self, mbs_, t):
        i = self.i
        v = self.store(i * self.h) if i % self.k == 0 else self.paper(self.sd.GetODE2Coordinates_t())
        om1, _, f = self.stp.inputs(t, v)
        self.update_axes(0.0)
        self.apply(om1, f)
        self.i = i + 1
        if self.bar is not None and self.i % 500 == 0:
            self.bar.update(500)
        return True

    def result(self, wall: float, meta=None) -> StartResult:
        if self.T[self.j - 1] < self.i * self.h - 0.5 * self.h:
            self.store(self.i * self.h)
        j = self.j
        return finish_result(self.st, self.T[:j], self.Q[:j], self.V[:j], self.LAM[:j], self.TE[:j], "exudyn",
                       self.i, wall, self.h, meta=meta)


def install(em: ExudynMachine, h: float, n_steps: int, save_every: int = 1, bar=None) -> _Recorder:
    """After ``mbs.Assemble()`` and ``finalize_mapping(ex)``: set the initial loads and install
    the machine's PreStep user function (fixed step h [s]); returns the recorder, whose
    ``result(wall_time)`` gives the :class:`StartResult` after the solver ran. A user with
    their own PreStep function calls the recorder from it instead (``rec(mbs, t)``)."""
    rec = _Recorder(em, h, n_steps, save_every, bar)
    rec.apply(0.0, rec.stp.initial_force(rec.paper(rec.sd.GetODE2Coordinates_t())))
    em.acc.start(em.ex.mbs, 0.0)
    em.ex.mbs.SetPreStepUserFunction(rec)
    return rec


def set_initial_displacement(em: ExudynMachine, q0) -> None:
    """After ``mbs.Assemble()`` and ``finalize_mapping(ex)``: start from the paper-coordinate
    displacement ``q0`` (rotor DOFs, optionally the load angle last; see
    :func:`~exudyn_rotor.machine.core.initial_displacement`) at rest."""
    import exudyn as exu
    from .core import initial_displacement
    ex, sd = em.ex, em.ex.mbs.systemData
    q = initial_displacement(em.structure(), q0)
    x = np.array(sd.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial), dtype=float)
    n_r = ex.T.shape[0]
    x[ex.paper_permutation()] = q[:n_r]
    if em.load_node is not None:
        x[int(ex.mbs.GetNodeODE2Index(em.load_node))] = q[n_r]
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates(list(x), configuration=cfg)


def run_exudyn(model, drive: Drive, spec: StartSpec, load=None, progress: bool = True, system=None,
               newton_tol: float = 1e-8, sparse: bool = True, q0=None, bars: str = "ring") -> StartResult:
    """Start the full multibody rotor (rigid bodies, bearings, the end bars as one exactly
    equivalent summed 6x6 connector per ring, the default as in the run-up's full model, or
    with ``bars="per-bar"`` 124 bar connectors: the same start to 1e-9 of the lateral motion,
    tests/test_start_coupled.py, at ~1/3 of the steps per second);
    ``q0``: an initial displacement (paper coordinates, default none)."""
    import exudyn as exu

    from ..exudyn_build.build import build_exudyn, finalize_mapping
    h = spec.dt
    N = spec.n_steps(model.source)
    ex = build_exudyn(model, speed_rpm=0.0, system=system, assemble_mbs=False, bars=bars)
    em = add_machine(ex, drive, load)
    sparse_shaft(em)
    ex.mbs.Assemble()
    finalize_mapping(ex)
    if q0 is not None:
        set_initial_displacement(em, q0)
    bar = progress_bar(N, "start (exudyn)", progress)
    rec = install(em, h, N, spec.save_every, bar)
    s = default_simulation_settings(N * h, h, integrator="trapezoidal", newton_tol=newton_tol)
    s.timeIntegration.numberOfSteps = N       # trapezoidal Newmark, as the NumPy engine
    s.timeIntegration.newton.absoluteTolerance = spin_roundoff_tolerance(rec.st.K, rec.st.e, drive, N * h,
                                                                         max(newton_tol, 1e-6))
    s.timeIntegration.generalizedAlpha.computeInitialAccelerations = True
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse if sparse else exu.LinearSolverType.EXUdense
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    ok = solver.SolveSystem(ex.mbs, s)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.update(N - bar.n); bar.close()
    if not ok:
        raise RuntimeError(f"Exudyn start stopped at t = {solver.it.currentTime:.6g} s: "
                           f"{solver.GetErrorString()}; try a smaller --dt")
    return rec.result(wall, meta={"newton_iterations": int(solver.it.newtonStepsCount),
                                  "jacobians": int(solver.it.newtonJacobiCount)})
