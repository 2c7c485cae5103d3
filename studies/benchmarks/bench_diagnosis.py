"""Benchmark: the whole close-the-loop diagnosis over the full effect library.

Times ``diagnose(model, data)`` (pairing rounds, base tuning, all 9 library effects with
their discrete scans, hold-out, verdict, localisation) on seeded synthetic data sets of
the default rotor (~35 measured modes with shapes), one process, OPENBLAS_NUM_THREADS=1.
Target: < 30 s per diagnosis on the 2-core machines. Prints wall and CPU time per case,
the median, and the ratio median / target. CPU time is printed because the machine is
shared: wall time includes waiting for the cores.

Issue 10.4: every standstill case is diagnosed twice in the same process, through the
model-copy path (``loop.updating.PARAMETRIC = False``: every fit step copies the model and
reassembles) and through the parametric matrices (``True``, the default); the ratio of their
CPU times is printed (target >= 2) with whether the two reports agree (verdict, effects,
choices, values within 1 % of their standard deviation).

Issue 9.5 (data at a declared test speed, gyroscopic splitting): ``n_speed`` cases at
3000 rpm are diagnosed with the former eigen-solve (``loop.sensitivity.REAL_GYRO = False``:
complex Hermitian eigh of the reduced first-order problem, ``SOLVE_CACHE = 0``) and with
today's (real-arithmetic clusters, repeated solves cached); their CPU ratio, the target
< 30 s CPU and whether the reports agree are printed.

Run: python studies/benchmarks/bench_diagnosis.py [n_cases [n_speed]]
"""
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

from exudyn_rotor import default_model_path, load_model  # noqa: E402
from exudyn_rotor.loop import sensitivity, updating  # noqa: E402
from exudyn_rotor.loop.diagnosis import diagnose  # noqa: E402
from exudyn_rotor.loop.synthetic import make_case  # noqa: E402

TARGET_S = 30.0
SPEED_RPM = 3000.0


def _report(d):
    """What must not change between the two paths: verdict, effects with choices, values
    (with their standard deviations)."""
    eff = [(n, c) for n, c in d.chosen.effects] if d.chosen else []
    f = d.chosen.fit if d.chosen else None
    vals = sorted(zip(f.names, np.asarray(f.values, float).tolist(),
                      np.asarray(f.std, float).tolist())) if f else []
    return d.verdict, eff, vals


def _same(a, b) -> bool:
    """Same verdict and effects; every value equal within 1 % of its standard deviation
    (the fits stop at their convergence tolerance: a flat direction may end a little apart)."""
    if a[:2] != b[:2] or [k for k, _, _ in a[2]] != [k for k, _, _ in b[2]]:
        return False
    return all(abs(x - y) <= max(1e-2 * max(sx, sy), 1e-9 * max(abs(x), abs(y)))
               for (_, x, sx), (_, y, sy) in zip(a[2], b[2]))


def _timed(model, data):
    sensitivity.clear_cache()
    t0, c0 = time.perf_counter(), time.process_time()
    d = diagnose(model, data, progress=False)
    return time.perf_counter() - t0, time.process_time() - c0, _report(d), d


def main(n_cases: int = 3, n_speed: int = 2) -> int:
    model = load_model(default_model_path())
    kinds = ["none", "bearing_stiffness", "added_mass", "element_stiffness", "broken_bars",
             "spin_speed"]
    wall, cpu, ratios, same = [], [], [], []
    for i in range(n_cases):
        case = make_case(900 + i, kinds[i % len(kinds)], model)
        res = {}
        for par in (False, True):
            updating.PARAMETRIC = par
            res[par] = _timed(model, case.data)
        updating.PARAMETRIC = True
        d = res[True][3]
        wall.append(res[True][0])
        cpu.append(res[True][1])
        ratios.append(res[False][1] / res[True][1])
        same.append(_same(res[False][2], res[True][2]))
        print(f"case {i} ({case.truth['effect']:18s}, {d.target.n} modes): {d.verdict:23s} "
              f"wall {wall[-1]:6.1f} s  cpu {cpu[-1]:6.1f} s  model-copy path cpu "
              f"{res[False][1]:6.1f} s  ratio {ratios[-1]:.2f}  same report: {same[-1]}")
    speed_kinds = ["added_mass", "bearing_stiffness", "none", "modulus_scale"]
    sp_cpu, sp_ratio, sp_same = [], [], []
    for i in range(n_speed):
        case = make_case(950 + i, speed_kinds[i % len(speed_kinds)], model, speed_rpm=SPEED_RPM)
        res = {}
        for new in (False, True):
            sensitivity.REAL_GYRO = new
            sensitivity.SOLVE_CACHE = 64 if new else 0
            res[new] = _timed(model, case.data)
        sensitivity.REAL_GYRO, sensitivity.SOLVE_CACHE = True, 64
        d = res[True][3]
        sp_cpu.append(res[True][1])
        sp_ratio.append(res[False][1] / res[True][1])
        sp_same.append(_same(res[False][2], res[True][2]))
        print(f"at {SPEED_RPM:.0f} rpm case {i} ({case.truth['effect']:18s}, {d.target.n} modes): "
              f"{d.verdict:23s} cpu {sp_cpu[-1]:6.1f} s (target < {TARGET_S:.0f} s: "
              f"{'MET' if sp_cpu[-1] < TARGET_S else 'NOT MET'})  former solve cpu "
              f"{res[False][1]:6.1f} s  ratio {sp_ratio[-1]:.2f}  same report: {sp_same[-1]}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    if cpu:
        mw, mc = float(np.median(wall)), float(np.median(cpu))
        print(f"standstill: median wall {mw:.1f} s, cpu {mc:.1f} s; target {TARGET_S:.0f} s; "
              f"ratio wall/target {mw / TARGET_S:.2f}, cpu/target {mc / TARGET_S:.2f}")
        print(f"parametric vs model-copy path: median CPU ratio {float(np.median(ratios)):.2f} "
              f"(target >= 2), same report in {sum(same)} of {len(same)} cases")
    if sp_cpu:
        print(f"at speed: median cpu {float(np.median(sp_cpu)):.1f} s (target < {TARGET_S:.0f} s), "
              f"former solve / today's: median CPU ratio {float(np.median(sp_ratio)):.2f}, "
              f"same report in {sum(sp_same)} of {len(sp_same)} cases")
    print(f"(load average {load:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main(*(int(a) for a in sys.argv[1:3])))
