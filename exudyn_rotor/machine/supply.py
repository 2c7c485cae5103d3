"""Supplies of the induction machine: direct-on-line, V/f ramp, prescribed torque.

A voltage supply gives the stator voltages in Krause's stationary qd frame,
``qd(t) -> (v_qs, v_ds)`` [V] (peak phase values, v_qs = V cos theta, v_ds = -V sin theta,
theta = the electrical angle of phase a, so ``switch_angle_deg`` is the phase-a voltage
angle at the instant of switching, t = 0) and its frequency ``frequency(t)`` [Hz].
An optional interruption OPENS the stator for ``off_time <= t < on_time`` (stator current
zero, the rotor flux decays with L_r / R_r; see ``InductionMachine.derivative_open``) and
recloses with the angle the supply has advanced meanwhile (out of phase with the
residual rotor flux: the severe transient).

:class:`TorqueSupply` is the simplest drive: no electrical states, the air-gap torque is
a static curve of the speed (Kloss' formula or a table), as the existing run-up drive.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Interruption:
    """Supply off from ``off_time`` to ``on_time`` [s] (re-closure at on_time)."""

    off_time: float
    on_time: float

    def on(self, t: float) -> bool:
        return not (self.off_time <= t < self.on_time)


@dataclass(frozen=True)
class DirectOnLine:
    """Balanced three-phase sine of peak phase voltage ``V_peak`` [V] and ``f_hz`` [Hz]
    switched at t = 0 with phase-a angle ``switch_angle_deg``."""

    V_peak: float
    f_hz: float
    switch_angle_deg: float = 0.0
    interruption: Interruption | None = None
    kind: str = "dol"

    def frequency(self, t: float) -> float:
        return self.f_hz

    def angle(self, t: float) -> float:
        return 2 * np.pi * self.f_hz * t + np.radians(self.switch_angle_deg)

    def amplitude(self, t: float) -> float:
        return self.V_peak

    def is_open(self, t: float) -> bool:
        """True while an interruption has the stator open."""
        return self.interruption is not None and not self.interruption.on(t)

    def qd(self, t: float) -> np.ndarray:
        """Supply voltages (v_qs, v_ds) [V] (the terminal voltage while open is not modelled;
        the machine uses its open-stator equations then)."""
        if self.is_open(t):
            return np.zeros(2)
        return np.array(self.qd_closed(t))

    def qd_closed(self, t: float) -> tuple[float, float]:
        """(v_qs, v_ds) [V] of the supply as if it were connected (ignores an interruption)."""
        th = self.angle(t)
        V = self.amplitude(t)
        return V * math.cos(th), -V * math.sin(th)

    def qd_closed_function(self):
        """:meth:`qd_closed` as a plain function of t (the start engines' hot path builds it
        once): for this constant supply with its constants taken out, the same arithmetic;
        a supply whose frequency or amplitude varies gives its own :meth:`qd_closed`."""
        if type(self) is not DirectOnLine:
            return self.qd_closed
        c_w, c_ph, c_v = float(2 * np.pi * self.f_hz), float(np.radians(self.switch_angle_deg)), float(self.V_peak)
        cos, sin = math.cos, math.sin

        def qd(t: float) -> tuple[float, float]:
            th = c_w * t + c_ph
            return c_v * cos(th), -c_v * sin(th)
        return qd


@dataclass(frozen=True)
class VfRamp(DirectOnLine):
    """Inverter V/f start: frequency ramps linearly from ``f_start`` to ``f_hz`` in
    ``ramp_time`` [s]; voltage V = V_boost + (V_peak - V_boost) f / f_hz (boost at low
    frequency), capped at V_peak. ``V_boost`` [V peak]."""

    f_start: float = 0.5
    ramp_time: float = 1.0
    V_boost: float = 0.0
    kind: str = "vf"

    def frequency(self, t: float) -> float:
        if t >= self.ramp_time:
            return self.f_hz
        return self.f_start + (self.f_hz - self.f_start) * max(t, 0.0) / self.ramp_time

    def angle(self, t: float) -> float:
        tt = min(max(t, 0.0), self.ramp_time)
        a = 2 * np.pi * (self.f_start * tt + 0.5 * (self.f_hz - self.f_start) * tt * tt / self.ramp_time)
        if t > self.ramp_time:
            a += 2 * np.pi * self.f_hz * (t - self.ramp_time)
        return a + np.radians(self.switch_angle_deg)

    def amplitude(self, t: float) -> float:
        f = self.frequency(t)
        return min(self.V_peak, self.V_boost + (self.V_peak - self.V_boost) * f / self.f_hz)


@dataclass(frozen=True)
class TorqueSupply:
    """Prescribed air-gap torque as a curve of the mechanical speed [rad/s] -> N m:
    Kloss' formula T = 2 T_b / (s / s_b + s_b / s), s = 1 - Omega / Omega_s, or a table."""

    breakdown_torque: float = 0.0
    breakdown_slip: float = 0.1
    sync_speed: float = 0.0
    table_speed: tuple = ()
    table_torque: tuple = ()
    kind: str = "torque"

    def torque(self, omega: float) -> float:
        if self.table_speed:
            return float(np.interp(omega, self.table_speed, self.table_torque))
        s = (self.sync_speed - omega) / self.sync_speed
        if abs(s) < 1e-12:
            return 0.0
        return 2.0 * self.breakdown_torque / (s / self.breakdown_slip + self.breakdown_slip / s)

    def frequency(self, t: float) -> float:
        return 0.0


def dol_for(machine, switch_angle_deg: float = 0.0, interruption=None) -> DirectOnLine:
    """The rated direct-on-line supply of ``machine`` (peak phase voltage sqrt(2) V_ph)."""
    return DirectOnLine(V_peak=float(np.sqrt(2.0) * machine.phase_voltage_rms), f_hz=machine.rated_frequency,
                        switch_angle_deg=switch_angle_deg, interruption=interruption)


def vf_for(machine, ramp_time: float, f_start: float = 0.5, boost: float = 0.03,
           switch_angle_deg: float = 0.0, interruption=None) -> VfRamp:
    """A V/f ramp to the rated point of ``machine``; ``boost`` = V_boost / V_rated."""
    Vp = float(np.sqrt(2.0) * machine.phase_voltage_rms)     # Python floats: the hot path's arithmetic
    return VfRamp(V_peak=Vp, f_hz=machine.rated_frequency, switch_angle_deg=switch_angle_deg,
                  interruption=interruption, f_start=f_start, ramp_time=ramp_time,
                  V_boost=boost * Vp)


def kloss_for(machine) -> TorqueSupply:
    """Kloss curve through the machine's own breakdown point (equivalent circuit)."""
    from scipy.optimize import minimize_scalar
    ws = machine.sync_speed
    r = minimize_scalar(lambda s: -machine.equivalent_circuit(s)["torque"], bounds=(1e-4, 1.0),
                        method="bounded", options={"xatol": 1e-9})
    return TorqueSupply(breakdown_torque=float(-r.fun), breakdown_slip=float(r.x), sync_speed=ws)
