"""The machine and the rotor coupled both ways: the pieces every start engine shares
(drive, structure, spec, stepper, result) and the NumPy engine; :mod:`.engines` dispatches.

Mechanics (paper coordinates, eq. 16 order, plus one load DOF when a load is given)::

    M q'' + (C0 + Omega G) q' + (K + Omega K_circ) q = w_T T_e - e_L T_L(Omega_L)

q includes the rigid spin (the torsion coordinates phi are total angles; K e = 0 for the
spin vector e). The air-gap torque T_e acts on the armature bodies, split by their length
(``w_T``); the machine sees the armature bodies' length-weighted mean speed
Omega = w_Omega . q' (the "rotor speed" of the fifth-order model). The load torque acts on
the load inertia (``e_L``), coupled to its shaft node by a spring-damper.

Time stepping (the same in every engine): trapezoidal Newmark (beta = 1/4, gamma = 1/2) for
the structure, the trapezoidal rule for the four flux linkages, staggered within a step:
from the state at the start of the step the speed at its end is predicted with the rigid
acceleration (T_e - T_L) / J_total, the flux linkages are advanced exactly for that
speed (they are linear in lambda for given speeds), and the air-gap torque at the end of
the step loads the structural step. The coupling is thus explicit in the speed predictor
(error O(h) in the speed's effect on the fluxes, second order elsewhere).

Why a PreStep user function and not an ODE1 object in Exudyn: the flux equations are
linear for a given speed, so their trapezoidal step is four lines of exact algebra; an
``ObjectGenericODE1`` would call Python inside every Newton iteration (and for numerical
Jacobians) and its torque would enter the structural Newton only through a Python load
function without Jacobian. The PreStep function is called once per step with the
step's end time, reads the multibody state (armature angle rates from ``ex.nodes``),
advances the machine and sets the loads, the same scheme as the NumPy engine, so the
two can be compared to the Newton tolerance.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..model.errors import InputError
from ..model.schema import RotorModel, dof_index
from .induction import InductionMachine
from .load import Load
from .supply import TorqueSupply

ENGINES = ("numpy", "exudyn", "exudyn-linear")
BETA, GAMMA = 0.25, 0.5


# ---- the machine and its supply ---------------------------------------------------
@dataclass
class Drive:
    """A machine on a supply (a voltage supply, or :class:`TorqueSupply` without states)."""

    machine: InductionMachine | None
    supply: object
    _fast: tuple = field(default=(None, None, None), init=False, repr=False, compare=False)
    _last_v: tuple = field(default=(None, None, None), init=False, repr=False, compare=False)

    @property
    def electrical(self) -> bool:
        return not isinstance(self.supply, TorqueSupply)

    def _voltage(self, t: float):
        """The supply's (v_qs, v_ds) at t; the last one is kept (a step's start is the
        previous step's end: the same instant, the same value)."""
        sl, tl, vl = self._last_v
        if t == tl and sl is self.supply:
            return vl
        v = self.supply.qd_closed(t)
        self._last_v = (self.supply, t, v)
        return v

    def step(self, lam, t0: float, t1: float, om0: float, om1: float):
        """(lambda at t1, T_e at t1) for speeds om0 -> om1 [rad/s] over the step."""
        if not self.electrical:
            return lam, float(self.supply.torque(om1))
        h = t1 - t0
        if self.supply.is_open(0.5 * (t0 + t1)):      # interruption: stator open over this step
            lam1 = self.machine.trapezoidal_step_open(lam, om0, om1, h)
            return lam1, self.machine.torque_scalar(lam1)
        # connected over the step (the voltage's one-sided limits at a switching)
        mf, hf, fast = self._fast
        if mf is not self.machine or abs(hf - h) > 1e-9 * h:      # t1 - t0 varies by round-off only
            fast = self.machine.trapezoidal_stepper(h)
            self._fast = (self.machine, h, fast)
        v0 = self._voltage(t0)
        return fast(lam, v0, self._voltage(t1), om0, om1)

    def torque(self, lam, om: float) -> float:
        return float(self.machine.torque(lam)) if self.electrical else float(self.supply.torque(om))


def machine_from_model(model: RotorModel) -> InductionMachine:
    """The :class:`InductionMachine` of the model's ``[motor]`` table."""
    m = model.motor
    if m is None:
        raise InputError(model.source, "motor", "is missing", "a [motor] table (see models/README.md)")
    return InductionMachine(R_s=m.R_s, R_r=m.R_r, L_ls=m.L_ls, L_lr=m.L_lr, L_m=m.L_m,
                            pole_pairs=m.pole_pairs, rated_voltage=m.rated_voltage,
                            rated_frequency=m.rated_frequency, connection=m.connection,
                            rated_power=m.rated_power, rated_speed_rpm=m.rated_speed_rpm)


def load_from_model(model: RotorModel) -> Load | None:
    m = model.motor
    if m is None or m.load is None:
        return None
    L = m.load
    return Load(node=L.node, inertia=L.inertia, stiffness=L.stiffness, damping=L.damping,
                kind=L.kind, torque_at_ref=L.torque, ref_speed=m.rated_speed_rpm * np.pi / 30.0)


# ---- the structure -------------------------------------------------------------------
def armature_weights(model: RotorModel) -> dict[int, float]:
    """{armature node: share of the air-gap torque}, by the length of each body's segment
    (boundaries at the mid-points between nodes and at the packet faces; without bars the
    end bodies extend half a pitch)."""
    a = model.armature
    if a is None:
        raise InputError(model.source, "armature", "is missing",
                         "an [armature] (the machine's torque acts on the armature bodies)")
    x = model.node_x()[np.array(a.nodes) - 1]
    mids = 0.5 * (x[1:] + x[:-1])
    lo = x[0] - 0.5 * (x[1] - x[0])
    hi = x[-1] + 0.5 * (x[-1] - x[-2])
    if model.end_bars is not None:
        faces = {s.side: s.x_packet for s in model.end_bars.sides}
        lo, hi = faces.get("left", lo), faces.get("right", hi)
    edges = np.r_[lo, mids, hi]
    L = np.diff(edges)
    return {nd: float(l / L.sum()) for nd, l in zip(a.nodes, L)}


@dataclass
class Structure:
    """Linear mechanics of a start: matrices over the rotor's DOFs + an optional load DOF."""

    M: np.ndarray
    C0: np.ndarray
    G: np.ndarray
    K: np.ndarray
    Kc: np.ndarray
    w_torque: np.ndarray      # air-gap torque distribution (sums to 1)
    w_speed: np.ndarray       # machine speed = w_speed . q'
    e: np.ndarray             # rigid spin vector (1 on every angle)
    load: Load | None = None
    load_dof: int | None = None
    n_rotor: int = 0

    @property
    def J(self) -> float:
        return float(self.e @ self.M @ self.e)


def structure_from_model(model: RotorModel, system=None, load: Load | None = None,
                         torsion_scale: float = 1.0) -> Structure:
    """The start's mechanics from the NumPy assembly (``assemble(model)``), with the load
    inertia coupled to its node's phi. ``torsion_scale`` multiplies every stiffness
    (to make the rotor practically rigid in checks)."""
    from ..assembly.system import assemble
    s = system if system is not None else assemble(model)
    n = s.n_dof
    e_r = np.zeros(n); e_r[3::6] = 1.0
    if np.max(np.abs(s.K @ e_r)) > 1e-9 * np.max(np.abs(s.K)):
        raise InputError(model.source, "bearing k_phi", "a torsional stiffness to ground holds the spin",
                         "no torsional bearing stiffness for a motor start")
    N = n + (1 if load is not None else 0)

    def grow(A):
        B = np.zeros((N, N)); B[:n, :n] = A
        return B
    M, C0, G = grow(s.M), grow(s.D + s.D_int), grow(s.G)
    K, Kc = grow(s.K * torsion_scale), grow(s.K_circ)
    e = np.zeros(N); e[:n] = e_r
    wt = np.zeros(N); ws = np.zeros(N)
    for nd, w in armature_weights(model).items():
        wt[dof_index(nd, "phi")] = w
        ws[dof_index(nd, "phi")] = w
    ld = None
    if load is not None:
        if not 1 <= load.node <= model.n_shaft_nodes:
            raise InputError(model.source, "motor.load.node", f"is {load.node}",
                             f"a shaft node 1..{model.n_shaft_nodes}")
        ld = n
        i = dof_index(load.node, "phi")
        e[ld] = 1.0
        M[ld, ld] = load.inertia
        for A, k in ((K, load.stiffness), (C0, load.damping)):
            A[i, i] += k; A[ld, ld] += k; A[i, ld] -= k; A[ld, i] -= k
    return Structure(M=M, C0=C0, G=G, K=K, Kc=Kc, w_torque=wt, w_speed=ws, e=e, load=load,
                     load_dof=ld, n_rotor=n)


# ---- the start and its result --------------------------------------------------------
@dataclass
class StartSpec:
    duration: float
    dt: float = 1e-4
    save_every: int = 1

    def n_steps(self, source=None) -> int:
        if not (self.duration > 0 and 0 < self.dt <= self.duration):
            raise InputError(source, "start", f"duration {self.duration} s, dt {self.dt} s",
                             "duration > 0 and 0 < dt <= duration [s]")
        return round(self.duration / self.dt)


@dataclass
class StartResult:
    """Saved history of a start. q: paper coordinates (rotor DOFs, plus the load angle last
    when there is a load), the rigid spin angle removed from every angle; speed = the
    armature's mean speed [rad/s]."""

    t: np.ndarray
    speed: np.ndarray
    angle: np.ndarray
    lam: np.ndarray
    torque: np.ndarray
    q: np.ndarray
    v: np.ndarray
    load_speed: np.ndarray
    coupling_torque: np.ndarray
    engine: str
    n_steps: int
    wall_time: float
    dt: float
    meta: dict = field(default_factory=dict)

    @property
    def steps_per_second(self) -> float:
        return self.n_steps / self.wall_time if self.wall_time > 0 else float("inf")


class Stepper:
    """What every engine does at a step boundary: predict, advance the machine, loads."""

    def __init__(self, st: Structure, drive: Drive, h: float):
        self.st, self.drive, self.h = st, drive, h
        self.lam = (0.0, 0.0, 0.0, 0.0)      # Python floats (see fast_advance)
        self._Te = None            # T_e of the current flux linkages (cached)
        self._t = None             # time of the current flux linkages (after a step)
        self._electrical = drive.electrical
        self.J = st.J
        self.Me = st.M @ st.e

    def inputs(self, t1: float, v) -> tuple[float, float, np.ndarray]:
        """(speed at t1 predicted, T_e at t1, load vector at t1) from the start-of-step
        velocities v; advances the flux linkages to t1."""
        st = self.st
        om0 = float(st.w_speed @ v)
        omL0 = float(v[st.load_dof]) if st.load is not None else om0
        om1, Te1, TL1 = self.advance(t1, om0, omL0)
        f = st.w_torque * Te1
        if st.load is not None:
            f[st.load_dof] -= TL1
        return om1, Te1, f

    def advance(self, t1: float, om0: float, omL0: float) -> tuple[float, float, float]:
        """(speed at t1 predicted, T_e at t1, load torque at t1) from the start-of-step machine
        speed om0 and load speed omL0 [rad/s]; advances the flux linkages to t1."""
        st, h = self.st, self.h
        Te0 = self._Te if (self._Te is not None and self._electrical) else self.drive.torque(self.lam, om0)
        TL0 = st.load.torque(omL0) if st.load is not None else 0.0
        acc = (Te0 - TL0) / self.J
        om1 = om0 + h * acc
        t0 = self._t if self._t is not None else t1 - h      # the previous step's end
        self.lam, Te1 = self.drive.step(self.lam, t0, t1, om0, om1)
        self._t = t1
        self._Te = Te1
        TL1 = st.load.torque(omL0 + h * acc) if st.load is not None else 0.0
        return om1, Te1, TL1

    def fast_advance(self):
        """:meth:`advance` as one closure ``adv(t1, om0, omL0)`` (the engines' hot path:
        the drive's step, the supply voltages and the load torque inlined, each voltage
        computed once). The same arithmetic in the same order, so bit-identical results;
        the stepper's ``lam``, ``_Te`` and ``_t`` are kept up to date (``lam`` as Python
        floats: NumPy scalars, e.g. of the initial ``np.zeros(4)``, would carry through
        every step at ~3x the cost per operation, the same IEEE results). Falls back to
        :meth:`advance` for a torque supply and for a supply with an interruption."""
        drive, st, h, J = self.drive, self.st, self.h, self.J
        sup = drive.supply
        if not self._electrical or getattr(sup, "interruption", None) is not None:
            return self.advance
        machine, qd = drive.machine, sup.qd_closed_function()
        load_torque = st.load.torque_function() if st.load is not None else None
        step, h_step = None, 0.0        # the machine's trapezoidal stepper and its h
        t_prev = v_prev = Te_prev = None  # the last step's end: time, voltages, T_e

        def adv(t1: float, om0: float, omL0: float) -> tuple[float, float, float]:
            nonlocal step, h_step, t_prev, v_prev, Te_prev
            if t_prev is None:          # the first step (as advance: T_e of lam, t0 = t1 - h)
                Te0 = self._Te if self._Te is not None else drive.torque(self.lam, om0)
                t0 = self._t if self._t is not None else t1 - h
                v0 = qd(t0)
                self.lam = tuple(float(x) for x in self.lam)
            else:
                Te0, t0, v0 = Te_prev, t_prev, v_prev
            TL0 = load_torque(omL0) if load_torque is not None else 0.0
            acc = (Te0 - TL0) / J
            om1 = om0 + h * acc
            hs = t1 - t0
            if step is None or abs(h_step - hs) > 1e-9 * hs:
                step, h_step = machine.trapezoidal_stepper(hs), hs
            v1 = qd(t1)
            self.lam, Te1 = step(self.lam, v0, v1, om0, om1)
            self._t = t_prev = t1
            self._Te = Te_prev = Te1
            v_prev = v1
            TL1 = load_torque(omL0 + h * acc) if load_torque is not None else 0.0
            return om1, Te1, TL1
        return adv

    def torque_now(self, om: float) -> float:
        """T_e [N m] of the current flux linkages (the cached value of the last step when
        electrical), the drive's torque at speed om [rad/s] otherwise."""
        if self._electrical and self._Te is not None:
            return self._Te
        return self.drive.torque(self.lam, om)

    def initial_force(self, v) -> np.ndarray:
        om = float(self.st.w_speed @ v)
        f = self.st.w_torque * self.drive.torque(self.lam, om)
        if self.st.load is not None:
            f[self.st.load_dof] -= self.st.load.torque(float(v[self.st.load_dof]))
        return f


def spin_roundoff_tolerance(K, e, drive: Drive, duration: float, floor: float = 1e-6) -> float:
    """Newton absolute tolerance [N] above the round-off floor of a residual that contains
    K q with the spin angle in q (K e = 0 holds only to round-off): 10 eps max|K[:, angles]|
    times the angle, bounded by the synchronous speed times the duration. The equations are
    linear (one modified Newton iteration solves a step); without this the solver chases
    round-off once the angle is large and aborts (seen after ~1.6 s of a DOL start)."""
    w = drive.machine.sync_speed if drive.machine is not None else float(getattr(drive.supply, "sync_speed", 0.0))
    ang = max(abs(w), 1.0) * duration
    Ka = np.asarray(K)[:, np.asarray(e) != 0]
    return max(floor, 10.0 * np.finfo(float).eps * float(np.max(np.abs(Ka))) * ang)


def progress_bar(total, desc, enabled):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="step", mininterval=0.5)


def finish_result(st: Structure, T, Q, V, LAM, TE, engine, n_steps, wall, h, meta=None) -> StartResult:
    speed = V @ st.w_speed
    angle = Q @ st.w_speed
    Qr = Q - np.outer(angle, st.e)
    Vr = V - np.outer(speed, st.e)
    if st.load is not None:
        i = dof_index(st.load.node, "phi")
        dq = Q[:, i] - Q[:, st.load_dof]
        dv = V[:, i] - V[:, st.load_dof]
        ct = st.load.stiffness * dq + st.load.damping * dv
        ls = V[:, st.load_dof]
    else:
        ct = np.zeros(len(T)); ls = speed
    return StartResult(t=T, speed=speed, angle=angle, lam=LAM, torque=TE, q=Qr, v=Vr,
                       load_speed=ls, coupling_torque=ct, engine=engine, n_steps=n_steps,
                       wall_time=wall, dt=h, meta=meta or {})


NUMPY_METHODS = ("auto", "spectral", "lu")
CHECK_EVERY = 64          # steps between the spectral path's finiteness checks


def run_numpy(st: Structure, drive: Drive, spec: StartSpec, progress: bool = True,
              omega0: float = 0.0, method: str = "lu", q0=None) -> StartResult:
    """The NumPy reference: Newmark on the assembled matrices. ``method``: ``"lu"``
    (default: S(Omega) LU-factorised every step, any matrices; equals the Exudyn engine to
    ~4e-9 over a DOL start), ``"spectral"`` (decoupled coordinates, :mod:`.spectral`; no
    factorisation per step, 4-6x faster, but over a whole 3.2 s DOL start of the bundled
    rotor it differs from the LU/Exudyn result by up to 6e-6 of the peak torque, 6e-8 after
    1 s), ``"auto"`` (spectral where it applies: symmetric positive definite S0, skew
    gyroscopic/circulatory part). ``q0``: the initial displacement (see
    :func:`initial_displacement`; default at rest, undeformed)."""
    if method not in NUMPY_METHODS:
        raise ValueError(f"method must be one of {NUMPY_METHODS}, not {method!r}")
    if method != "lu":
        from .spectral import split
        sp = split(st.M, st.C0, st.G, st.K, st.Kc, spec.dt)
        if sp is not None:
            return _run_spectral(st, drive, spec, sp, progress, omega0, q0)
        if method == "spectral":
            raise ValueError("the spectral path needs S0 symmetric positive definite and a skew "
                             "gyroscopic/circulatory part; use method='lu'")
    return _run_lu(st, drive, spec, progress, omega0, q0)


def initial_displacement(st: Structure, q0) -> np.ndarray:
    """The start's initial displacement over all of ``st``'s DOFs: None = zeros; else paper
    coordinates of the rotor (length ``st.n_rotor``, the load angle starts at 0) or of the
    rotor and the load; finite. An initial deflection is a lateral excitation of a start
    (the start's torque alone leaves an axisymmetric rotor straight)."""
    n = st.M.shape[0]
    q = np.zeros(n)
    if q0 is None:
        return q
    x = np.asarray(q0, dtype=float).ravel()
    if len(x) not in (st.n_rotor, n) or not np.all(np.isfinite(x)):
        raise ValueError(f"q0 must be {st.n_rotor} (rotor) or {n} finite paper coordinates, "
                         f"got {len(x)}{'' if np.all(np.isfinite(x)) else ' with non-finite values'}")
    q[:len(x)] = x
    return q


def _initial(st: Structure, stp: Stepper, drive: Drive, omega0: float, q0=None):
    q = initial_displacement(st, q0); v = omega0 * st.e
    om = float(st.w_speed @ v)
    a = np.linalg.solve(st.M, stp.initial_force(v) - (st.C0 + om * st.G) @ v - (st.K + om * st.Kc) @ q)
    return q, v, a, drive.torque(stp.lam, om)


def _march(st: Structure, drive: Drive, spec: StartSpec, progress: bool, omega0: float, method: str,
           stepper_for, q0=None) -> StartResult:
    """The scaffolding of the NumPy start: initial state, time loop, saved history,
    progress bar, timing, result. ``stepper_for(stp, q, v, a, N)`` returns the method's
    ``(step, x0, xv0, to_paper)``: ``step(i, t) -> (x, xv, Te1)`` advances the machine and
    the structure to t = i h (and checks for divergence), x/xv are its coordinates and
    rates (z-space for the spectral method), ``to_paper`` maps saved rows to paper
    coordinates."""
    h = spec.dt
    N = spec.n_steps()
    k_save = max(1, int(spec.save_every))
    stp = Stepper(st, drive, h)
    q, v, a, Te0 = _initial(st, stp, drive, omega0, q0)
    step, x, xv, to_paper = stepper_for(stp, q, v, a, N)
    ns = N // k_save + 2
    T = np.zeros(ns); X = np.zeros((ns, len(x))); XV = np.zeros_like(X)
    LAM = np.zeros((ns, 4)); TE = np.zeros(ns)
    T[0], X[0], XV[0], TE[0] = 0.0, x, xv, Te0
    j = 1
    bar = progress_bar(N, "start (numpy)", progress)
    t0 = time.perf_counter()
    for i in range(1, N + 1):
        t = i * h
        x, xv, Te1 = step(i, t)
        if i % k_save == 0 or i == N:
            T[j], X[j], XV[j], LAM[j], TE[j] = t, x, xv, stp.lam, Te1
            j += 1
        if bar is not None and i % 500 == 0:
            bar.update(500)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.update(N - bar.n); bar.close()
    return finish_result(st, T[:j], to_paper(X[:j]), to_paper(XV[:j]), LAM[:j], TE[:j], "numpy", N, wall, h,
                         meta={"method": method})


def _run_spectral(st: Structure, drive: Drive, spec: StartSpec, sp, progress: bool, omega0: float, q0=None):
    from .spectral import step as spectral_step

    def stepper_for(stp, q, v, a, N):
        z, zv, za = sp.Vinv @ q, sp.Vinv @ v, sp.Vinv @ a
        # machine speed and load speed = W2 @ zv (one product; the load row repeats the
        # speed without a load)
        W2 = np.vstack([st.w_speed @ sp.V, sp.V[st.load_dof] if st.load is not None else st.w_speed @ sp.V])
        Fw = sp.V.T @ st.w_torque                             # z-space load vectors
        Fl = sp.V[st.load_dof] if st.load is not None else None
        state = [z, zv, za]

        def step(i, t):
            z, zv, za = state
            om0, omL0 = (W2 @ zv).tolist()
            om1, Te1, TL1 = stp.advance(t, om0, omL0)
            r = Te1 * Fw if Fl is None else Te1 * Fw - TL1 * Fl
            z, zv, za = state[:] = spectral_step(sp, r, z, zv, za, om1)
            if (i % CHECK_EVERY == 0 or i == N) and not math.isfinite(float(z @ z)):
                raise RuntimeError(f"start diverged by t = {t:.6g} s (non-finite state); try a smaller --dt")
            return z, zv, Te1
        return step, z, zv, lambda Z: Z @ sp.V.T

    return _march(st, drive, spec, progress, omega0, "spectral", stepper_for, q0)


def _run_lu(st: Structure, drive: Drive, spec: StartSpec, progress: bool, omega0: float, q0=None):
    h = spec.dt
    b, g = BETA, GAMMA
    c_m, c_c = 1.0 / (b * h * h), g / (b * h)
    S0 = c_m * st.M + c_c * st.C0 + st.K          # S = S0 + Omega S1 (one pattern per run)
    S1 = c_c * st.G + st.Kc

    def stepper_for(stp, q, v, a, N):
        state = [q, v, a]

        def step(i, t):
            q, v, a = state
            om1, Te1, f = stp.inputs(t, v)
            C = st.C0 + om1 * st.G
            S = S0 + om1 * S1
            rhs = (f + st.M @ (c_m * q + v / (b * h) + (0.5 / b - 1.0) * a)
                   + C @ (c_c * q + (g / b - 1.0) * v + h * (0.5 * g / b - 1.0) * a))
            q1 = sla.lu_solve(sla.lu_factor(S, check_finite=False), rhs, check_finite=False)
            a1 = c_m * (q1 - q) - v / (b * h) - (0.5 / b - 1.0) * a
            v = v + h * ((1.0 - g) * a + g * a1)
            state[:] = q1, v, a1
            if not np.all(np.isfinite(q1)):
                raise RuntimeError(f"start diverged at t = {t:.6g} s (non-finite state); try a smaller --dt")
            return q1, v, Te1
        return step, q, v, lambda X: X

    return _march(st, drive, spec, progress, omega0, "lu", stepper_for, q0)
