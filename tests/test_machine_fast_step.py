"""The start engines' hot path is the reference arithmetic, bit for bit.

* ``InductionMachine.trapezoidal_stepper`` writes the complex 2x2 flux solve in real
  arithmetic; reference: the same solve written with Python complex numbers here (the
  former implementation), on random states, voltages and speeds.
* ``Stepper.fast_advance`` (one closure: supply voltages, machine step, load torque) against
  ``Stepper.advance`` step by step for every supply and load kind.
"""
import random

import numpy as np
import pytest

from exudyn_rotor import assemble, default_model_path, load_model
from exudyn_rotor.machine import Interruption, dol_for, kloss_for, vf_for
from exudyn_rotor.machine.core import Drive, Stepper, load_from_model, machine_from_model, structure_from_model
from exudyn_rotor.machine.load import KINDS, Load


def _complex_stepper(mach, h):
    """The trapezoidal flux step with complex numbers (reference)."""
    A = mach._A0
    a11, a12, a21, a22 = float(A[0, 0]), float(A[0, 2]), float(A[2, 0]), float(A[2, 2])
    a, b = float(mach._Linv[0, 0]), float(mach._Linv[0, 2])
    p, hh = float(mach.pole_pairs), 0.5 * h
    c11, c12, c21 = 1.0 + hh * a11, hh * a12, hh * a21
    m11, m12, m21 = 1.0 - hh * a11, -hh * a12, -hh * a21

    def step(lam0, v0, v1, omega0, omega1):
        l0, l1, l2, l3 = lam0
        zs0, zr0 = complex(l0, l1), complex(l2, l3)
        r_s = c11 * zs0 + c12 * zr0 + hh * complex(v0[0] + v1[0], v0[1] + v1[1])
        r_r = c21 * zs0 + (1.0 + hh * complex(a22, -p * omega0)) * zr0
        m22 = 1.0 - hh * complex(a22, -p * omega1)
        det = m11 * m22 - m12 * m21
        zs1 = (r_s * m22 - m12 * r_r) / det
        zr1 = (m11 * r_r - m21 * r_s) / det
        q0, q1, q2, q3 = zs1.real, zs1.imag, zr1.real, zr1.imag
        return (q0, q1, q2, q3), 1.5 * p * (q1 * (a * q0 + b * q2) - q0 * (a * q1 + b * q3))
    return step


@pytest.fixture(scope="module")
def model():
    return load_model(default_model_path())


def test_real_arithmetic_flux_step_is_the_complex_one(model):
    mach = machine_from_model(model)
    rng = random.Random(7)
    for h in (1e-4, 3.7e-5):
        fast, ref = mach.trapezoidal_stepper(h), _complex_stepper(mach, h)
        for _ in range(5000):
            lam = tuple(rng.uniform(-5, 5) for _ in range(4))
            v0, v1 = (rng.uniform(-600, 600), rng.uniform(-600, 600)), (rng.uniform(-600, 600), rng.uniform(-600, 600))
            w0, w1 = rng.uniform(-500, 500), rng.uniform(-500, 500)
            assert fast(lam, v0, v1, w0, w1) == ref(lam, v0, v1, w0, w1)


def _supplies(mach):
    return {"dol": dol_for(mach, switch_angle_deg=30.0), "vf": vf_for(mach, ramp_time=0.01),
            "interrupted": dol_for(mach, interruption=Interruption(0.004, 0.006)), "kloss": kloss_for(mach)}


@pytest.mark.parametrize("supply", ["dol", "vf", "interrupted", "kloss"])
@pytest.mark.parametrize("kind", [None] + sorted(KINDS))
def test_fast_advance_equals_advance(model, supply, kind):
    mach = machine_from_model(model)
    base = load_from_model(model)
    load = None if kind is None else Load(node=base.node, inertia=base.inertia, stiffness=base.stiffness,
                                          damping=base.damping, kind=kind, torque_at_ref=base.torque_at_ref or 100.0,
                                          ref_speed=base.ref_speed)
    st = structure_from_model(model, system=assemble(model), load=load)
    h = 1e-4
    a = Stepper(st, Drive(mach, _supplies(mach)[supply]), h)
    b = Stepper(st, Drive(mach, _supplies(mach)[supply]), h)
    adv = b.fast_advance()
    om = omL = 0.0
    for i in range(1, 120):
        t = i * h          # as Exudyn's step ends: accumulated times, not exact multiples
        ra, rb = a.advance(t, om, omL), adv(t, om, omL)
        assert ra == rb and tuple(a.lam) == tuple(b.lam) and a.torque_now(om) == b.torque_now(om)
        om, omL = ra[0], 0.9 * ra[0] - 0.1
    assert np.any(np.asarray(a.lam) != 0.0) or supply == "kloss"
    # the hot path stays in Python floats (NumPy scalars cost ~3x per operation; the
    # stepper's initial np.zeros(4) and the supplies' np.float64 V_peak used to carry them)
    if supply in ("dol", "vf"):
        assert all(type(x) is float for x in b.lam) and type(rb[1]) is float, [type(x) for x in b.lam]


@pytest.mark.parametrize("method", ["spectral", "lu"])
@pytest.mark.parametrize("save_every", [1, 7])
def test_numpy_start_history_layout(model, method, save_every):
    """Both NumPy methods share one time loop (machine.core._march): the saved instants are
    0, k h, 2k h, ... and always the end N h; the first row is the initial state (at rest
    relative to the spin omega0); the machine's torque at t = 0 is the drive's. The two
    methods agree to their documented difference (spectral vs LU, 1e-8 relative here)."""
    from exudyn_rotor.machine.core import StartSpec, run_numpy
    mach = machine_from_model(model)
    st = structure_from_model(model, system=assemble(model), load=load_from_model(model))
    N, h = 250, 1e-4
    r = run_numpy(st, Drive(mach, dol_for(mach)), StartSpec(N * h, h, save_every=save_every),
                  progress=False, method=method, omega0=2.0)
    want = np.r_[np.arange(0, N, save_every), N] * h
    assert np.array_equal(r.t, np.unique(want))
    assert r.meta["method"] == method and r.n_steps == N
    assert np.max(np.abs(r.q[0])) < 1e-12 and abs(r.speed[0] - 2.0) < 1e-12 and r.torque[0] == 0.0
    assert np.all(np.isfinite(r.q)) and len(r.lam) == len(r.t) == len(r.torque)
    other = run_numpy(st, Drive(mach, dol_for(mach)), StartSpec(N * h, h, save_every=save_every),
                      progress=False, method="lu" if method == "spectral" else "spectral", omega0=2.0)
    assert np.max(np.abs(other.torque - r.torque)) < 1e-8 * np.max(np.abs(r.torque))
