"""Benchmark: run-up steps per second of every engine on the same run-up, in one process.

    OPENBLAS_NUM_THREADS=1 python studies/benchmarks/bench_runup.py [--duration 0.2] [--full-duration 0.05]

Ramp 0 -> 9000 rpm in 0.2 s, dt = 1e-4 s, unbalance 1e-3 kg m at node 8, 50 N m 2x torque
ripple, bundled rotor (108 DOF). Rows (all trapezoidal Newmark, same loads):

* exact step        : the minimal spectral-split step (S0 = L L^T and the real Schur form
                      of L^-1 B L^-T once; per step two mat-vecs + 2x2 solves, loads
                      precomputed), nothing else: the reference rate of issue 10
* numpy (spectral)  : exudyn_rotor.runup.integrate_newmark, method "spectral"
* numpy (LU)        : the same engine with an LU factorisation per step (the former engine)
* exudyn-linear     : one NodeGenericODE2; Omega G rescaled inside Exudyn per step, loads
                      from a precomputed schedule, chunk Jacobians at mid-chunk speed
* exudyn-linear (per-step inputs): the former PreStep evaluating the loads every step
* exudyn-linear (motor drive): the same engine with a Kloss motor drive (Omega, Omega' and
                      the loads from the state each step, the varying matrices rescaled);
                      its cost per step against the scheduled ramp's (target <= 1.5)
* exudyn-linear START (machine): the machine-coupled DOL start of exudyn_rotor.machine
                      (fifth-order machine stepped in the PreStep, the model's load), the same
                      duration and step; its cost per step against the scheduled ramp's
                      (issue 12 target <= 1.5; also studies/benchmarks/bench_startup.py)
* exudyn-full ring  : the multibody model with one summed 6x6 connector per ring
* exudyn-full per-bar: the same engine with the 124 bar connectors
* exudyn-full ring (Omega' term): the ring form with ``omega_dot_term=True``

The full model's absolute target (>= 10k steps/s where issue 10 measured 3.6k for the
full model and 7.3k for the former NumPy LU engine) is also shown machine-independently:
the ratio full ring / numpy (LU) must reach 10k / 7.3k = 1.37 (it was 3.6 / 7.3 = 0.49).

Rates are medians of ``--rounds`` interleaved rounds. Prints steps/s, the ratios the
targets of issue 10 ask for (numpy >= 0.5 x exact step; exudyn-linear >= 2 x former;
full model ring >= 10k steps/s, equal to per-bar), and the agreement of each result
(ring vs per-bar also per kind of coordinate and at a tight Newton tolerance).
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from exudyn_rotor import assemble, default_model_path, load_model  # noqa: E402
from exudyn_rotor.analysis.response import Unbalance  # noqa: E402
from exudyn_rotor.runup import (LinearRunup, MotorDrive, RunupSpec, SpeedRamp, TorqueRipple,  # noqa: E402
                                integrate_newmark, run_exudyn_full, run_exudyn_linear)
from exudyn_rotor.runup.numpy_engine import SpectralSplit  # noqa: E402


def exact_step_rate(prob) -> tuple[float, np.ndarray]:
    """Minimal spectral-split integration (ramp); returns (steps/s, final q)."""
    h = prob.spec.dt
    sp = SpectralSplit.build(prob, h)
    c_m, c_c, c_v = 4 / h ** 2, 2 / h, 4 / h
    _, om, _, _, S = prob.ramp_schedule()
    R = S @ sp.Fz.T
    q, v = prob.initial_state()
    Vi = np.linalg.inv(sp.V)
    z, zv, za = Vi @ q, Vi @ v, Vi @ prob.initial_acceleration(q, v)
    Mz, Cz, w, p2 = sp.Mz, sp.Cz, sp.w, 2 * sp.p
    wg = w / c_c
    t0 = time.perf_counter()
    for i in range(prob.n_steps):
        o = om[i]
        y = c_c * z + zv
        r = R[i] + Mz @ (c_m * z + c_v * zv + za) + Cz @ y
        rp, yp = r[:p2].reshape(-1, 2), y[:p2].reshape(-1, 2)
        r0 = rp[:, 0] + o * wg * yp[:, 1]
        r1 = rp[:, 1] - o * wg * yp[:, 0]
        ow = o * w
        den = 1 + ow * ow
        rp[:, 0] = (r0 - ow * r1) / den
        rp[:, 1] = (r1 + ow * r0) / den
        a1 = c_m * (r - z) - c_v * zv - za
        zv = zv + 0.5 * h * (za + a1)
        z, za = r, a1
    wall = time.perf_counter() - t0
    return prob.n_steps / wall, sp.V @ z


def relerr(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def ring_vs_per_bar(pf, last) -> None:
    """The full model's two bar forms compared honestly: each kind of coordinate against
    its own maximum, at the engine's default Newton tolerance (rel = abs = 1e-6: the phi
    coordinates hold the absolute spin angle, so much tighter tolerances can fall below the
    residual's round-off floor on long runs) and at 1e-8 (two untimed runs). The torsion difference is the Newton tolerance (it falls with it);
    the lateral one is the per-bar form's second-order geometric term (bar twist under the
    transmitted torque I_ring Omega' times the ring's tilt, proportional to Omega', zero at
    constant speed; see tests/test_runup.py), which one 6x6 connector per ring cannot hold."""
    lat = np.sort(np.r_[1:108:6, 2:108:6, 4:108:6, 5:108:6])
    tight = {b: run_exudyn_full(pf, progress=False, bars=b, rel_tol=1e-8, abs_tol=1e-8)
             for b in ("ring", "per-bar")}
    for label, rr, pb in (("Newton 1e-6", last["exudyn-full ring"], last["exudyn-full per-bar"]),
                          ("Newton 1e-8", tight["ring"], tight["per-bar"])):
        tor = relerr(rr.q[:, 3::6], pb.q[:, 3::6])
        print(f"ring vs per-bar at {label}: all {relerr(rr.q, pb.q):.1e}  torsion {tor:.1e} "
              f"(target 1e-8: {'MET' if tor <= 1e-8 else 'NOT MET'})  lateral {relerr(rr.q[:, lat], pb.q[:, lat]):.1e} "
              "(geometric, proportional to Omega')")
    print(f"  (at Newton 1e-8 the ring form runs {tight['ring'].steps_per_second:.0f} steps/s, "
          f"per-bar {tight['per-bar'].steps_per_second:.0f}; one untimed-round sample each)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.2, help="run-up time for linear/numpy [s] (default 0.2)")
    ap.add_argument("--full-duration", type=float, default=0.05, help="run-up time for the full model [s] (default 0.05)")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (median; default 3)")
    ap.add_argument("--dt", type=float, default=1e-4, help="time step [s] (default 1e-4)")
    a = ap.parse_args(argv)

    model = load_model(default_model_path())
    system = assemble(model)

    def spec(duration, drive=SpeedRamp(9000.0, 0.2), **kw):
        return RunupSpec(drive, duration=duration, dt=a.dt,
                         unbalances=[Unbalance(8, 1e-3)], ripples=[TorqueRipple(50.0, 2.0)], **kw)

    p = LinearRunup(system, spec(a.duration))
    pm = LinearRunup(system, spec(a.duration, MotorDrive.kloss(2000.0, 0.1, 9000.0)))
    pf = LinearRunup(system, spec(a.full_duration))
    pfo = LinearRunup(system, spec(a.full_duration, omega_dot_term=True))
    from exudyn_rotor.machine import dol_for
    from exudyn_rotor.machine.engines import Drive, StartSpec, machine_from_model, run_start
    mach = machine_from_model(model)
    runs = {
        "exact step": lambda: exact_step_rate(p),
        "numpy (spectral)": lambda: integrate_newmark(p, progress=False, method="spectral"),
        "numpy (LU, former)": lambda: integrate_newmark(p, progress=False, method="lu"),
        "exudyn-linear (schedule)": lambda: run_exudyn_linear(p, progress=False),
        "exudyn-linear (per-step, former)": lambda: run_exudyn_linear(p, progress=False, schedule=False),
        "exudyn-linear (motor drive)": lambda: run_exudyn_linear(pm, progress=False),
        "exudyn-linear START (machine)": lambda: run_start(model, Drive(mach, dol_for(mach)),
                                                           StartSpec(a.duration, a.dt), engine="exudyn-linear",
                                                           progress=False, system=system),
        "exudyn-full ring": lambda: run_exudyn_full(pf, progress=False, bars="ring"),
        "exudyn-full per-bar": lambda: run_exudyn_full(pf, progress=False, bars="per-bar"),
        "exudyn-full ring (Omega' term)": lambda: run_exudyn_full(pfo, progress=False, bars="ring"),
    }
    rates = {k: [] for k in runs}
    last = {}
    for _ in range(max(1, a.rounds)):
        for name, fn in runs.items():
            out = fn()
            if isinstance(out, tuple):
                rates[name].append(out[0]); last[name] = out[1]
            else:
                rates[name].append(out.steps_per_second); last[name] = out
    med = {k: float(np.median(v)) for k, v in rates.items()}
    ref = last["numpy (LU, former)"]
    print(f"run-up 0 -> 9000 rpm in 0.2 s, dt = {a.dt:g} s, {p.n_steps} steps (full model {pf.n_steps}), "
          f"108 DOF, unbalance + 2x ripple; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, "
          f"median of {a.rounds} interleaved rounds; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'engine':<34} {'steps/s':>10} {'agreement':>30}")
    for name in runs:
        r = last[name]
        if name == "exact step":
            agree = f"final q vs LU {np.max(np.abs(r - ref.q[-1])) / np.max(np.abs(ref.q[-1])):.1e}"
        elif name in ("exudyn-linear (motor drive)", "exudyn-linear START (machine)"):
            agree = f"speed at end {r.speed[-1] * 30 / np.pi:.0f} rpm"
        elif name == "exudyn-full ring (Omega' term)":
            agree = f"term changes q by {relerr(r.q, last['exudyn-full ring'].q):.1e}"
        elif name.startswith("exudyn-full"):
            agree = "" if "per-bar" in name else (
                f"vs per-bar {relerr(r.q, last['exudyn-full per-bar'].q):.1e}")
        else:
            agree = f"vs numpy LU {np.max(np.abs(r.q - ref.q)) / np.max(np.abs(ref.q)):.1e}"
        print(f"{name:<34} {med[name]:>10.0f} {agree:>30}")
    ring_vs_per_bar(pf, last)

    def per_round(a_, b_):
        """Ratio a/b of each round (neighbours in time share the machine's load), as
        (median, min, max) over the rounds."""
        r = np.asarray(rates[a_]) / np.asarray(rates[b_])
        return float(np.median(r)), float(r.min()), float(r.max())

    rows = [("numpy (spectral) / exact step", per_round("numpy (spectral)", "exact step"), 0.5),
            ("numpy (spectral) / numpy (LU)", per_round("numpy (spectral)", "numpy (LU, former)"), None),
            ("exudyn-linear / former", per_round("exudyn-linear (schedule)", "exudyn-linear (per-step, former)"), 2.0),
            ("exudyn-full ring / per-bar", per_round("exudyn-full ring", "exudyn-full per-bar"), None),
            ("exudyn-full ring: term on / off", per_round("exudyn-full ring (Omega' term)", "exudyn-full ring"), None)]
    print("ratios: median over rounds of the per-round ratio [min .. max]")
    for label, (val, lo, hi), target in rows:
        t = "" if target is None else f"  (target >= {target:g}: {'MET' if val >= target else 'NOT MET'})"
        print(f"ratio {label:<32} = {val:6.2f} [{lo:.2f} .. {hi:.2f}]{t}")
    cost, lo, hi = per_round("exudyn-linear (schedule)", "exudyn-linear (motor drive)")
    print(f"cost per step exudyn-linear motor drive / ramp = {cost:6.2f} [{lo:.2f} .. {hi:.2f}]  "
          f"(target <= 1.5: {'MET' if cost <= 1.5 else 'NOT MET'})")
    cost, lo, hi = per_round("exudyn-linear (schedule)", "exudyn-linear START (machine)")
    print(f"cost per step exudyn-linear START / ramp       = {cost:6.2f} [{lo:.2f} .. {hi:.2f}]  "
          f"(target <= 1.5: {'MET' if cost <= 1.5 else 'NOT MET'})")
    rel = med["exudyn-full ring"] / med["numpy (LU, former)"]
    print(f"ratio exudyn-full ring / numpy (LU)    = {rel:6.2f}  (issue 10 machine: former 0.49; "
          f"10k steps/s there = 1.37: {'MET' if rel >= 10000 / 7300 else 'NOT MET'})")
    ok = med["exudyn-full ring"] >= 1e4
    print(f"exudyn-full ring: {med['exudyn-full ring']:.0f} steps/s on this machine "
          f"(target >= 10000: {'MET' if ok else 'NOT MET'})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
