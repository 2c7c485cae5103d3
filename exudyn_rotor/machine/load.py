"""The driven load: an inertia on a coupling spring at a shaft node, with a load torque.

T_L(Omega_L) = T_rated_load * (Omega_L / Omega_ref)^n with n = 0 ('constant'),
1 ('proportional') or 2 ('quadratic'), Omega_ref the machine's rated speed; the constant
load acts only once the load turns forward (T_L = 0 at Omega_L <= 0 for the constant kind,
a friction-like load cannot drive the rotor backwards).
"""
from __future__ import annotations

from dataclasses import dataclass

KINDS = {"constant": 0, "proportional": 1, "quadratic": 2}


@dataclass(frozen=True)
class Load:
    """node: paper shaft node of the coupling; inertia [kg m^2]; stiffness [N m/rad] and
    damping [N m s/rad] of the coupling; kind; torque [N m] at ref_speed [rad/s]."""

    node: int
    inertia: float
    stiffness: float
    damping: float = 0.0
    kind: str = "quadratic"
    torque_at_ref: float = 0.0
    ref_speed: float = 1.0

    def torque(self, omega: float) -> float:
        """Load torque [N m] opposing the rotation at the load speed omega [rad/s]."""
        return self.torque_function()(omega)

    def torque_function(self):
        """:meth:`torque` as a plain function of omega with the kind resolved (the start
        engines' hot path builds it once)."""
        n, T, ref = KINDS[self.kind], self.torque_at_ref, self.ref_speed
        if n == 0:
            return lambda omega: T if omega > 0 else 0.0
        if n == 1:
            return lambda omega: T * omega / ref
        ref2 = ref ** 2
        return lambda omega: T * omega * abs(omega) / ref2
