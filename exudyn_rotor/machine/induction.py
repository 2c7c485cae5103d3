"""The induction machine's standard dynamic model (fifth order with the mechanical speed).

Form: Krause, Wasynczuk, Sudhoff, *Analysis of Electric Machinery and Drive Systems*
(IEEE Press/Wiley, 2nd ed. 2002, ch. 4 "Symmetrical induction machine"), the
qd0 equations in the **stationary reference frame** (omega = 0, Krause's superscript s),
written with flux linkages [Wb] (Krause writes psi = omega_b lambda; here lambda itself)
and inductances instead of reactances; rotor quantities referred to the stator (primes
dropped in the code)::

    d lambda_qs / dt = v_qs - R_s i_qs
    d lambda_ds / dt = v_ds - R_s i_ds
    d lambda_qr / dt = v_qr - R_r i_qr + omega_r lambda_dr
    d lambda_dr / dt = v_dr - R_r i_dr - omega_r lambda_qr

    lambda_qs = L_ls i_qs + L_m (i_qs + i_qr),   lambda_qr = L_lr i_qr + L_m (i_qs + i_qr)
    (d-axis alike),   T_e = (3/2) p (lambda_ds i_qs - lambda_qs i_ds)

omega_r = p Omega is the ELECTRICAL rotor speed (p pole pairs, Omega the mechanical speed
[rad/s]); the fifth state is Omega itself, supplied by the mechanical model (a rigid
inertia here in :func:`rigid_start`, the multibody rotor in :mod:`.engines`). The
squirrel cage is short-circuited: v_qr = v_dr = 0. Krause's amplitude-invariant
transformation: a balanced set v_as = V cos(theta_e), v_bs, v_cs = V cos(theta_e -/+ 2pi/3)
gives v_qs = V cos(theta_e), v_ds = -V sin(theta_e) (V = peak phase voltage), and power
P = (3/2)(v_qs i_qs + v_ds i_ds).

The parameters are those of one phase of the winding as connected (star: phase voltage =
V_line / sqrt(3); delta: phase voltage = V_line).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: the state names, in order
STATES = ("lambda_qs", "lambda_ds", "lambda_qr", "lambda_dr")


@dataclass(frozen=True)
class InductionMachine:
    """Equivalent-circuit parameters (per phase, rotor referred to the stator).

    R_s, R_r [Ohm]; L_ls, L_lr, L_m [H]; pole_pairs p; rated line voltage [V rms] and
    frequency [Hz]; connection 'star' or 'delta'; rated power [W] and speed [rpm] are
    for reporting (rated torque = P / Omega)."""

    R_s: float
    R_r: float
    L_ls: float
    L_lr: float
    L_m: float
    pole_pairs: int
    rated_voltage: float
    rated_frequency: float
    connection: str = "star"
    rated_power: float = 0.0
    rated_speed_rpm: float = 0.0

    # ---- derived -------------------------------------------------------------
    @property
    def L_s(self) -> float:
        return self.L_ls + self.L_m

    @property
    def L_r(self) -> float:
        return self.L_lr + self.L_m

    @property
    def phase_voltage_rms(self) -> float:
        """Rated winding phase voltage [V rms]."""
        return self.rated_voltage / np.sqrt(3.0) if self.connection == "star" else self.rated_voltage

    @property
    def sync_speed(self) -> float:
        """Mechanical synchronous speed at the rated frequency [rad/s]."""
        return 2.0 * np.pi * self.rated_frequency / self.pole_pairs

    @property
    def rated_torque(self) -> float:
        """Rated torque P / Omega_rated [N m] (0 when no rated point is given)."""
        if self.rated_power <= 0 or self.rated_speed_rpm <= 0:
            return 0.0
        return self.rated_power / (self.rated_speed_rpm * 2.0 * np.pi / 60.0)

    def inductance_matrix(self) -> np.ndarray:
        """L with lambda = L i, order (qs, ds, qr, dr)."""
        Ls, Lr, Lm = self.L_s, self.L_r, self.L_m
        return np.array([[Ls, 0, Lm, 0], [0, Ls, 0, Lm], [Lm, 0, Lr, 0], [0, Lm, 0, Lr]], float)

    def inverse_inductance(self) -> np.ndarray:
        """L^-1 (currents from flux linkages), closed form of the 2x2 blocks."""
        return self._Linv.copy()

    @cached_property
    def _Linv(self) -> np.ndarray:
        Ls, Lr, Lm = self.L_s, self.L_r, self.L_m
        det = Ls * Lr - Lm * Lm
        a, b, c = Lr / det, -Lm / det, Ls / det
        return np.array([[a, 0, b, 0], [0, a, 0, b], [b, 0, c, 0], [0, b, 0, c]], float)

    # ---- the equations --------------------------------------------------------
    @cached_property
    def _A0(self) -> np.ndarray:
        return -np.diag([self.R_s, self.R_s, self.R_r, self.R_r]) @ self._Linv

    def currents(self, lam) -> np.ndarray:
        """(i_qs, i_ds, i_qr, i_dr) [A] from the flux linkages (..., 4) [Wb]."""
        return np.asarray(lam) @ self._Linv.T

    def torque(self, lam) -> np.ndarray:
        """Air-gap torque T_e [N m] = 3/2 p (lambda_ds i_qs - lambda_qs i_ds)."""
        lam = np.asarray(lam)
        i = self.currents(lam)
        return 1.5 * self.pole_pairs * (lam[..., 1] * i[..., 0] - lam[..., 0] * i[..., 1])

    def state_matrix(self, omega_r: float) -> np.ndarray:
        """A(omega_r) with d lambda/dt = A lambda + B v_s (linear for a given speed)."""
        A = self._A0.copy()
        A[2, 3] += omega_r
        A[3, 2] -= omega_r
        return A

    def derivative(self, lam, v_qd, omega_mech: float) -> np.ndarray:
        """d lambda / dt for stator voltages v_qd = (v_qs, v_ds) [V] and speed [rad/s]."""
        lam = np.asarray(lam, float)
        i = self.currents(lam)
        wr = self.pole_pairs * omega_mech
        return np.array([v_qd[0] - self.R_s * i[0],
                         v_qd[1] - self.R_s * i[1],
                         -self.R_r * i[2] + wr * lam[3],
                         -self.R_r * i[3] - wr * lam[2]])

    def trapezoidal_step(self, lam0, v0, v1, omega0: float, omega1: float, h: float) -> np.ndarray:
        """One trapezoidal-rule step of the flux linkages over h [s], speeds [rad/s] at both
        ends (the equations are linear in lambda for given speeds, so this is exact algebra).

        Solved as the equivalent 2x2 COMPLEX system of the space vectors z = lambda_q + j lambda_d
        (dz_s/dt = v_s - R_s i_s, dz_r/dt = -R_r i_r - j omega_r z_r, i = L^-1 z), which is
        the 4x4 real system of :meth:`state_matrix` (tests check both), in plain floats."""
        a11, a12, a21, a22 = self._A0c
        p = self.pole_pairs
        hh = 0.5 * h
        l0, l1, l2, l3 = (float(x) for x in lam0)
        zs0 = complex(l0, l1)
        zr0 = complex(l2, l3)
        w0, w1 = -1j * p * omega0, -1j * p * omega1
        r_s = zs0 + hh * (a11 * zs0 + a12 * zr0) + hh * complex(float(v0[0] + v1[0]), float(v0[1] + v1[1]))
        r_r = zr0 + hh * (a21 * zs0 + (a22 + w0) * zr0)
        m11, m12 = 1.0 - hh * a11, -hh * a12
        m21, m22 = -hh * a21, 1.0 - hh * (a22 + w1)
        det = m11 * m22 - m12 * m21
        zs1 = (r_s * m22 - m12 * r_r) / det
        zr1 = (m11 * r_r - m21 * r_s) / det
        return np.array([zs1.real, zs1.imag, zr1.real, zr1.imag])

    def trapezoidal_stepper(self, h: float):
        """A function ``(lam0, v0, v1, omega0, omega1) -> (lam1, T_e1)`` doing
        :meth:`trapezoidal_step` over the fixed step h [s] and :meth:`torque_scalar` of the
        result, with every speed-independent constant precomputed (the engines' hot path;
        lam1 a tuple of floats). The complex 2x2 solve on (z_s, z_r) is written out in real
        arithmetic: CPython's complex products and quotient (Smith's algorithm) operation
        for operation, so the result is bit-identical to the complex form, about 2x faster
        (no complex objects)."""
        a11, a12, a21, a22 = self._A0c
        a, b = self._Linv_s
        p = float(self.pole_pairs)
        hh = 0.5 * float(h)
        c11, c12, c21 = 1.0 + hh * a11, hh * a12, hh * a21
        m11, m12, m21 = 1.0 - hh * a11, -hh * a12, -hh * a21
        kT = 1.5 * p
        er = 1.0 + hh * a22             # real parts of 1 + hh (a22 - i p w) ...
        m22r = 1.0 - hh * a22           # ... and of 1 - hh (a22 - i p w)
        mp = -p
        d0 = m11 * m22r - m12 * m21     # real part of det (its imaginary part is m11 m22i)

        def step(lam0, v0, v1, omega0, omega1):
            l0, l1, l2, l3 = lam0
            # r_s = c11 z_s0 + c12 z_r0 + hh (v0 + v1)
            rsr = c11 * l0 + c12 * l2 + hh * (v0[0] + v1[0])
            rsi = c11 * l1 + c12 * l3 + hh * (v0[1] + v1[1])
            # r_r = c21 z_s0 + (1 + hh (a22 - i p omega0)) z_r0
            ei0 = hh * (mp * omega0)
            rrr = c21 * l0 + (er * l2 - ei0 * l3)
            rri = c21 * l1 + (er * l3 + ei0 * l2)
            # m22 = 1 - hh (a22 - i p omega1), det = m11 m22 - m12 m21
            m22i = 0.0 - hh * (mp * omega1)
            di = m11 * m22i
            # z_s1 = (r_s m22 - m12 r_r) / det, z_r1 = (m11 r_r - m21 r_s) / det
            n1r = rsr * m22r - rsi * m22i - m12 * rrr
            n1i = rsr * m22i + rsi * m22r - m12 * rri
            n2r = m11 * rrr - m21 * rsr
            n2i = m11 * rri - m21 * rsi
            if abs(d0) >= abs(di):
                ratio = di / d0
                den = d0 + di * ratio
                q0, q1 = (n1r + n1i * ratio) / den, (n1i - n1r * ratio) / den
                q2, q3 = (n2r + n2i * ratio) / den, (n2i - n2r * ratio) / den
            else:
                ratio = d0 / di
                den = d0 * ratio + di
                q0, q1 = (n1r * ratio + n1i) / den, (n1i * ratio - n1r) / den
                q2, q3 = (n2r * ratio + n2i) / den, (n2i * ratio - n2r) / den
            return (q0, q1, q2, q3), kT * (q1 * (a * q0 + b * q2) - q0 * (a * q1 + b * q3))
        return step

    @cached_property
    def _A0c(self) -> tuple:
        """(a11, a12, a21, a22) of -R L^-1 on (z_s, z_r)."""
        A = self._A0
        return float(A[0, 0]), float(A[0, 2]), float(A[2, 0]), float(A[2, 2])

    def torque_scalar(self, lam) -> float:
        """T_e [N m] of one state (plain floats, the hot path of the start engines)."""
        a, b = self._Linv_s
        l0, l1, l2, l3 = (float(x) for x in lam)
        return 1.5 * self.pole_pairs * (l1 * (a * l0 + b * l2) - l0 * (a * l1 + b * l3))

    @cached_property
    def _Linv_s(self) -> tuple:
        return float(self._Linv[0, 0]), float(self._Linv[0, 2])

    # ---- stator open (a supply interruption) --------------------------------------
    def open_stator(self, lam) -> np.ndarray:
        """Flux linkages with the stator current forced to zero (breaker open): the rotor
        flux is kept, lambda_s = (L_m / L_r) lambda_r."""
        lam = np.asarray(lam, float)
        k = self.L_m / self.L_r
        return np.array([k * lam[2], k * lam[3], lam[2], lam[3]])

    def derivative_open(self, lam, omega_mech: float) -> np.ndarray:
        """d lambda / dt with the stator open (i_s = 0): the rotor flux decays with
        L_r / R_r and turns with the rotor; the stator flux follows it."""
        wr = self.pole_pairs * omega_mech
        a = self.R_r / self.L_r
        dr = np.array([-a * lam[2] + wr * lam[3], -a * lam[3] - wr * lam[2]])
        k = self.L_m / self.L_r
        return np.array([k * dr[0], k * dr[1], dr[0], dr[1]])

    def trapezoidal_step_open(self, lam0, omega0: float, omega1: float, h: float) -> np.ndarray:
        """Trapezoidal step of the open-stator equations (see :meth:`derivative_open`)."""
        a = self.R_r / self.L_r
        p = self.pole_pairs

        def A(w):
            return np.array([[-a, p * w], [-p * w, -a]])
        lr0 = np.asarray(lam0, float)[2:]
        lr1 = np.linalg.solve(np.eye(2) - 0.5 * h * A(omega1), lr0 + 0.5 * h * A(omega0) @ lr0)
        return self.open_stator(np.r_[0.0, 0.0, lr1])

    # ---- energy -----------------------------------------------------------
    def input_power(self, lam, v_qd) -> np.ndarray:
        i = self.currents(lam)
        return 1.5 * (v_qd[..., 0] * i[..., 0] + v_qd[..., 1] * i[..., 1])

    def copper_losses(self, lam) -> np.ndarray:
        i = self.currents(lam)
        return 1.5 * (self.R_s * (i[..., 0] ** 2 + i[..., 1] ** 2)
                      + self.R_r * (i[..., 2] ** 2 + i[..., 3] ** 2))

    def magnetic_energy(self, lam) -> np.ndarray:
        """W = 3/2 * 1/2 lambda^T L^-1 lambda [J] (amplitude-invariant scaling)."""
        lam = np.asarray(lam)
        i = self.currents(lam)
        return 0.75 * np.sum(lam * i, axis=-1)

    # ---- steady state: the equivalent circuit ---------------------------------------
    def equivalent_circuit(self, slip: float, V_phase_rms: float | None = None,
                           f_hz: float | None = None) -> dict:
        """Steady state from the per-phase T-equivalent circuit (independent of the dq
        equations): stator and rotor phase current [A rms, complex], air-gap torque [N m]
        T = 3 |I_r|^2 R_r / (s omega_s_mech)."""
        V = self.phase_voltage_rms if V_phase_rms is None else V_phase_rms
        f = self.rated_frequency if f_hz is None else f_hz
        we = 2 * np.pi * f
        Zs = self.R_s + 1j * we * self.L_ls
        Zm = 1j * we * self.L_m
        Zr = self.R_r / slip + 1j * we * self.L_lr
        Is = V / (Zs + Zm * Zr / (Zm + Zr))
        Ir = -Is * Zm / (Zm + Zr)
        T = 3.0 * abs(Ir) ** 2 * self.R_r / slip / (we / self.pole_pairs)
        return {"I_s": Is, "I_r": Ir, "torque": T}

    def steady_torque(self, omega_mech, f_hz: float | None = None, V_phase_rms: float | None = None):
        """Steady-state torque [N m] at mechanical speed(s) [rad/s] (equivalent circuit)."""
        f = self.rated_frequency if f_hz is None else f_hz
        ws = 2 * np.pi * f / self.pole_pairs
        out = []
        for w in np.atleast_1d(omega_mech):
            s = (ws - w) / ws
            out.append(0.0 if abs(s) < 1e-12 else self.equivalent_circuit(s, V_phase_rms, f)["torque"])
        return np.array(out) if np.ndim(omega_mech) else out[0]


_KRAUSE_SOURCE = """Parameters: Krause, Wasynczuk, Sudhoff, Analysis of Electric Machinery and
    Drive Systems, 2nd ed. (IEEE Press 2002), induction-machine parameter table (3, 50, 500,
    2250 hp; 4 poles, 60 Hz, reactances at 60 Hz), as reprinted in Table II of L. Wang,
    J. Jatskevich et al. (approximate voltage-behind-reactance induction machine model for
    the EMTP, IEEE Trans.); checked in tests/test_machine_published.py. Star-connected
    (phase voltage = line / sqrt(3)). Returns (machine, J [kg m^2])."""


def _krause(hp, V, rpm, rs, xls, xm, xlr, rr, J):
    wb = 2 * np.pi * 60.0
    m = InductionMachine(R_s=rs, R_r=rr, L_ls=xls / wb, L_lr=xlr / wb, L_m=xm / wb, pole_pairs=2,
                         rated_voltage=float(V), rated_frequency=60.0, connection="star",
                         rated_power=hp * 745.7, rated_speed_rpm=float(rpm))
    return m, J


def krause_3hp() -> tuple[InductionMachine, float]:
    """Krause's 3-hp machine: 220 V, 1710 rpm; r_s = 0.435, X_ls = X_lr' = 0.754, X_M = 26.13,
    r_r' = 0.816 Ohm, J = 0.089 kg m^2. """
    return _krause(3, 220, 1710, 0.435, 0.754, 26.13, 0.754, 0.816, 0.089)


def krause_50hp() -> tuple[InductionMachine, float]:
    """Krause's 50-hp machine: 460 V, 1705 rpm; r_s = 0.087, X_ls = X_lr' = 0.302,
    X_M = 13.08, r_r' = 0.228 Ohm, J = 1.662 kg m^2. """
    return _krause(50, 460, 1705, 0.087, 0.302, 13.08, 0.302, 0.228, 1.662)


def krause_500hp() -> tuple[InductionMachine, float]:
    """Krause's 500-hp machine: 2300 V, 1773 rpm; r_s = 0.262, X_ls = X_lr' = 1.206,
    X_M = 54.02, r_r' = 0.187 Ohm, J = 11.06 kg m^2. """
    return _krause(500, 2300, 1773, 0.262, 1.206, 54.02, 1.206, 0.187, 11.06)


def krause_2250hp() -> tuple[InductionMachine, float]:
    """Krause's 2250-hp machine: 2300 V, 1786 rpm; r_s = 0.029, X_ls = X_lr' = 0.226,
    X_M = 13.04, r_r' = 0.022 Ohm, J = 63.87 kg m^2. """
    return _krause(2250, 2300, 1786, 0.029, 0.226, 13.04, 0.226, 0.022, 63.87)


for _f in (krause_3hp, krause_50hp, krause_500hp, krause_2250hp):
    _f.__doc__ += _KRAUSE_SOURCE
