"""Run-up simulation: Exudyn vs the NumPy reference integrator, the full multibody model vs
the linear fast path, run-up vs steady state away from criticals, and the passage through
a critical speed against run-up theory (Jeffcott rotor).

Run-up theory reference (undamped Jeffcott rotor, constant angular acceleration alpha,
lambda = alpha / omega_n^2, unbalance eccentricity eps): by stationary phase the forward
whirl amplitude during the passage is |r| / eps = 1/2 sqrt(pi / lambda) |F(x)| with the
Fresnel integral F(x) = C(x) + 1/2 + i (S(x) + 1/2) and x = (Omega - omega_n) / sqrt(pi alpha);
|F| is largest at x_p = 1.2172 (|F| = 1.6556), so the peak is delayed to
Omega_p / omega_n = 1 + x_p sqrt(pi lambda) ~ 1 + 2.16 sqrt(lambda) and reduced to
1.467 eps / sqrt(lambda) (the classical Lewis (1932) result; the same sqrt(lambda) laws as
in Markert & Seidler 2001). An independent SciPy solve_ivp integration of the two-plane
(complex) Jeffcott equation checks the damped case.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import fresnel

from exudyn_rotor import assemble
from exudyn_rotor.analysis.response import Unbalance, unbalance_response
from exudyn_rotor.runup import (LinearRunup, MotorDrive, RunupSpec, SpeedRamp,
                                         TorqueRipple, demodulate, peak_speed, run_exudyn_full,
                                         run_exudyn_linear, run_runup)
from exudyn_rotor.runup import integrate_newmark
from exudyn_rotor.model.errors import InputError
from exudyn_rotor.model.schema import dof_index

from jeffcott_models import jeffcott

RPM = 2 * np.pi / 60


def _fresnel_peak():
    x = np.linspace(0.0, 3.0, 30001)
    S, C = fresnel(x)
    F = np.abs((C + 0.5) + 1j * (S + 0.5))
    k = int(np.argmax(F))
    return x[k], F[k]


@pytest.fixture(scope="module")
def system(default_model):
    return assemble(default_model)


def _relerr(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_exudyn_fast_path_matches_numpy_reference_ramp(system):
    spec = RunupSpec(SpeedRamp(9000.0, 0.2), duration=0.06, dt=1e-4,
                     unbalances=[Unbalance(8, 1e-3, 30.0)], ripples=[TorqueRipple(50.0, 2.0)])
    p = LinearRunup(system, spec)
    ref = integrate_newmark(p, progress=False)
    ex = run_exudyn_linear(p, progress=False)
    assert ex.q.shape == ref.q.shape == (601, 108)
    for node, dof in ((8, "v"), (8, "w"), (3, "v"), (8, "phi"), (17, "theta")):
        i = dof_index(node, dof)
        # same scheme: the difference is the Newton tolerance (relative 1e-8)
        assert _relerr(ex.q[:, i], ref.q[:, i]) < 5e-5, (node, dof)


def test_exudyn_fast_path_matches_numpy_reference_motor_and_rigid_speed(system):
    drive = MotorDrive.kloss(2000.0, 0.1, 9000.0, load_coeff=0.002)
    spec = RunupSpec(drive, duration=0.05, dt=1e-4, unbalances=[Unbalance(8, 1e-3)],
                     ripples=[TorqueRipple(20.0, 6.0, "supply")], supply_hz=150.0)
    p = LinearRunup(system, spec)
    ref = integrate_newmark(p, progress=False)
    ex = run_exudyn_linear(p, progress=False)
    assert _relerr(ex.speed, ref.speed) < 1e-7
    i = dof_index(8, "v")
    # Newton tolerance 1e-6 in motor mode (the phi coordinates carry the spin angle)
    assert _relerr(ex.q[:, i], ref.q[:, i]) < 5e-4
    # the rigid spin follows J Omega' = T_m(Omega) - T_L(Omega) (+ zero-mean ripple)
    J = p.J
    sol = solve_ivp(lambda t, w: [(drive.torque(w[0]) - drive.load(w[0])) / J], (0, 0.05), [0.0],
                    rtol=1e-10, atol=1e-10, dense_output=True)
    w_ref = sol.sol(ref.t)[0]
    assert np.max(np.abs(ref.speed - w_ref)) < 2e-3 * np.max(w_ref)


@pytest.mark.parametrize("drive", [SpeedRamp(9000.0, 0.2), MotorDrive.kloss(2000.0, 0.1, 9000.0)],
                         ids=["ramp", "motor"])
def test_full_multibody_model_matches_fast_path(system, drive):
    """Full model (true rotation, 124 bar connectors) vs the linear fast path: the
    differences are geometric nonlinearity and the Newton tolerance 1e-6."""
    spec = RunupSpec(drive, duration=0.03, dt=1e-4,
                     unbalances=[Unbalance(8, 1e-3)], ripples=[TorqueRipple(50.0, 2.0)])
    p = LinearRunup(system, spec)
    lin = run_exudyn_linear(p, progress=False)
    full = run_exudyn_full(p, progress=False)
    assert full.q.shape == lin.q.shape
    for node, dof in ((8, "v"), (8, "w"), (17, "v"), (8, "phi")):
        i = dof_index(node, dof)
        assert _relerr(full.q[:, i], lin.q[:, i]) < 2e-3, (node, dof)


def test_runup_equals_steady_state_away_from_criticals(system):
    """Slow ramp to 5000 rpm (first bending critical ~6700-7000 rpm): the demodulated 1x
    amplitude equals the frequency-domain unbalance response within 2 %."""
    unb = [Unbalance(8, 1e-3)]
    spec = RunupSpec(SpeedRamp(5000.0, 1.5), duration=1.5, dt=1e-4, unbalances=unb, save_every=2)
    r = run_runup(system, spec, engine="exudyn-linear", progress=False)
    checked = 0
    for node in (8, 3):
        sp, X = demodulate(r.t, r.q[:, dof_index(node, "v")], r.angle, r.speed, n_rev=4)
        ss = unbalance_response(system, sp / RPM, unb)
        Q = ss.Q[:, dof_index(node, "v")]
        sel = (sp > 1500 * RPM) & (sp < 4800 * RPM)
        assert np.count_nonzero(sel) > 20
        err = np.abs(np.abs(X[sel]) - np.abs(Q[sel])) / np.abs(Q[sel])
        assert np.max(err) < 0.02, (node, np.max(err))
        checked += 1
    assert checked == 2


@pytest.mark.parametrize("lam", [pytest.param(1e-4, marks=pytest.mark.slow), 3e-4, 1e-3])
def test_undamped_jeffcott_passage_matches_fresnel_theory(lam):
    model, k, m = jeffcott(rho=0.0785)
    s = assemble(model)
    wn = np.sqrt(k / m)
    me = 1e-5
    T = 1.3 * wn / (lam * wn ** 2)
    spec = RunupSpec(SpeedRamp(1.3 * wn / RPM, T), T, 2 * np.pi / wn / 40, [Unbalance(2, me)])
    r = run_runup(s, spec, engine="numpy", progress=False)
    Wp, Ap = peak_speed(r, 2)
    xp, Fp = _fresnel_peak()
    shift_theory = xp * np.sqrt(np.pi * lam)
    assert Wp / wn - 1 > 0.5 * shift_theory                     # delayed ...
    assert abs((Wp / wn - 1) - shift_theory) < 0.15 * shift_theory
    A_theory = 0.5 * np.sqrt(np.pi / lam) * Fp * me / m
    assert Ap == pytest.approx(A_theory, rel=0.03)


def _jeffcott_ivp(k, m, c, me, alpha, T):
    """Independent reference: m r'' + c r' + k r = me (Omega^2 - i Omega') e^{i phi}, r = y + i z."""
    def f(t, y):
        r = y[0] + 1j * y[1]; rd = y[2] + 1j * y[3]
        W = alpha * t; ph = 0.5 * alpha * t * t
        rdd = (me * (W * W - 1j * alpha) * np.exp(1j * ph) - c * rd - k * r) / m
        return [rd.real, rd.imag, rdd.real, rdd.imag]
    t = np.linspace(0, T, 200001)
    sol = solve_ivp(f, (0, T), [0, 0, 0, 0], t_eval=t, method="DOP853", rtol=1e-9, atol=1e-14)
    rad = np.hypot(sol.y[0], sol.y[1])
    kmax = int(np.argmax(rad))
    return alpha * t[kmax], rad[kmax]


def test_damped_jeffcott_passage_trend_and_independent_integration():
    """zeta = 1 %: the faster the ramp, the later and lower the peak, always below the
    steady-state maximum eps / (2 zeta); lambda = 1e-3 against solve_ivp."""
    zeta = 0.01
    model0, k, m = jeffcott(rho=0.0785)
    wn = np.sqrt(k / m)
    ext = 2 * zeta * wn                     # external damping [1/s]: c = ext * m
    model, _, _ = jeffcott(external=ext, rho=0.0785)
    s = assemble(model)
    me = 1e-5
    eps = me / m
    out = []
    for lam, n_per_period in ((3e-4, 40), (1e-3, 80), (4e-3, 40)):
        T = 1.4 * wn / (lam * wn ** 2)
        spec = RunupSpec(SpeedRamp(1.4 * wn / RPM, T), T, 2 * np.pi / wn / n_per_period,
                         [Unbalance(2, me)])
        r = run_runup(s, spec, engine="numpy", progress=False)
        out.append(peak_speed(r, 2))
        if lam == 1e-3:
            Wr, Ar = _jeffcott_ivp(k, m, ext * m, me, lam * wn ** 2, T)
            assert out[-1][0] == pytest.approx(Wr, rel=1e-3)
            assert out[-1][1] == pytest.approx(Ar, rel=3e-3)
    W = np.array([o[0] for o in out]) / wn
    A = np.array([o[1] for o in out]) / eps
    assert np.all(np.diff(W) > 0) and np.all(np.diff(A) < 0)
    ss_max = 1 / (2 * zeta * np.sqrt(1 - zeta ** 2))
    assert np.all(A < ss_max) and A[0] > 0.7 * ss_max and 1.0 < W[0] < 1.04


def test_bad_runup_input_is_input_error(system):
    with pytest.raises(InputError, match="supply"):
        LinearRunup(system, RunupSpec(SpeedRamp(1000, 1.0), 0.1, 1e-4,
                                      ripples=[TorqueRipple(1.0, 2.0, "supply")]))
    with pytest.raises(InputError, match="unbalance"):
        LinearRunup(system, RunupSpec(SpeedRamp(1000, 1.0), 0.1, 1e-4, [Unbalance(99, 1e-3)]))
    with pytest.raises(InputError, match="dt"):
        LinearRunup(system, RunupSpec(SpeedRamp(1000, 1.0), 0.1, 0.0))


def test_cli_runup_writes_outputs(tmp_path):
    from exudyn_rotor.cli import main
    from pathlib import Path
    DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "models" / "squirrel_cage_rotor.toml"
    rc = main(["runup", str(DEFAULT_MODEL), "--to-rpm", "3000", "--duration", "0.1",
               "--unbalance", "8:1e-3", "--torque-ripple", "10:2", "--campbell-speeds", "5",
               "--n-track", "4", "--out", str(tmp_path)])
    assert rc == 0
    d = np.load(tmp_path / "runup.npz")
    assert d["q"].shape[1] == 108 and d["bar_force"].shape[1:] == (124, 3)
    assert d["bar_moment"].shape == d["bar_force"].shape and len(d["time"]) == d["q"].shape[0]
    assert len(d["bar_time"]) == d["bar_force"].shape[0]
    assert "bearing_force__drive_end" in d.files
    for f in ("amplitude_vs_speed.png", "spectrogram.png", "campbell_runup.png", "summary.json"):
        assert (tmp_path / f).stat().st_size > 0
    assert main(["runup", str(DEFAULT_MODEL), "--to-rpm", "3000", "--duration", "0.1",
                 "--unbalance", "x:1", "--out", str(tmp_path)]) == 2


def test_bar_loads_of_runup_match_exudyn_bar_connectors(system):
    """Each bar's load from its 12x12 stiffness (rotor frame, bar at beta_i + spin angle),
    against Exudyn's own RigidBodySpringDamper output of that bar in the full model after
    one revolution at 3000 rpm. Exudyn's ForceLocal/TorqueLocal = K (marker1 - marker0) =
    K (ring - packet), the opposite sign of the load transmitted to the ring."""
    import exudyn as exu
    from exudyn_rotor.analysis.response import bar_load_map, rotate_lateral, to_bar_frame
    spec = RunupSpec(SpeedRamp(3000.0, 1.0, from_rpm=3000.0), duration=0.02, dt=1e-4,
                     unbalances=[Unbalance(8, 1e-2)])
    r = run_exudyn_full(LinearRunup(system, spec), progress=False, bars="per-bar")
    ex = r.meta["exudyn"]
    bm = bar_load_map(system.model)
    L = to_bar_frame(bm.loads(rotate_lateral(r.q[-1], r.angle[-1])), bm.beta)
    for key in (("left", 1), ("left", 20), ("right", 40), ("right", 62)):
        j = bm.names.index(f"{key[0]}:{key[1]}")
        F = np.asarray(ex.mbs.GetObjectOutput(ex.bar_connectors[key], exu.OutputVariableType.ForceLocal))
        M = np.asarray(ex.mbs.GetObjectOutput(ex.bar_connectors[key], exu.OutputVariableType.TorqueLocal))
        assert np.linalg.norm(F + L[j, :3]) < 0.03 * np.linalg.norm(L[j, :3]), key
        assert np.linalg.norm(M + L[j, 3:]) < 0.03 * np.linalg.norm(L[j, 3:]), key
        assert np.abs(F[1] + L[j, 1]) < 1e-4 * np.abs(L[j, 1])   # radial: exact to 1e-4


def test_cli_motor_drive_and_bad_motor_spec(tmp_path):
    from pathlib import Path
    from exudyn_rotor.cli import main
    model = Path(__file__).resolve().parent.parent / "models" / "squirrel_cage_rotor.toml"
    rc = main(["runup", str(model), "--to-rpm", "9000", "--duration", "0.05", "--motor", "kloss:3000:0.1:9000",
               "--load-coeff", "0.001", "--torque-ripple", "20:6:supply", "--supply-hz", "150",
               "--no-plots", "--out", str(tmp_path)])
    assert rc == 0
    d = np.load(tmp_path / "runup.npz")
    # Kloss start torque 2 T_b / (1/s_b + s_b) accelerates the free rotor: speed grows
    assert d["speed_rpm"][-1] > 0 and np.all(np.diff(d["speed_rpm"]) > -1e-6)
    for bad in ("kloss:3000:1.5:9000", "kloss:x:0.1:9000", "star:1:2:3"):
        assert main(["runup", str(model), "--to-rpm", "9000", "--duration", "0.01", "--motor", bad,
                     "--no-plots", "--out", str(tmp_path)]) == 2
    assert main(["runup", str(model), "--to-rpm", "9000", "--duration", "0.01", "--torque-ripple", "5:2:supply",
                 "--no-plots", "--out", str(tmp_path)]) == 2   # supply ripple without --supply-hz


@pytest.mark.slow
def test_full_model_matches_fast_path_through_the_critical(system):
    """0 -> 9000 rpm in 0.6 s through the first bending criticals (6660/7018 rpm)."""
    spec = RunupSpec(SpeedRamp(9000.0, 0.6), duration=0.6, dt=1e-4, unbalances=[Unbalance(8, 1e-3)],
                     ripples=[TorqueRipple(50.0, 2.0)], save_every=2)
    p = LinearRunup(system, spec)
    lin = run_exudyn_linear(p, progress=False)
    full = run_exudyn_full(p, progress=False)
    for node in (8, 17, 3):
        for dof in ("v", "w"):
            i = dof_index(node, dof)
            assert _relerr(full.q[:, i], lin.q[:, i]) < 2e-3, (node, dof)
    assert peak_speed(full, 8)[1] == pytest.approx(peak_speed(lin, 8)[1], rel=1e-3)


def _ring_vs_per_bar(system, drive, tol, ripple=0.0, duration=0.01, me=1e-3):
    """(lateral, torsion, all) differences ring vs per-bar, each relative to its own
    maximum, both forms at Newton rel/abs tolerance ``tol``."""
    spec = RunupSpec(drive, duration=duration, dt=1e-4, unbalances=[Unbalance(8, me)],
                     ripples=[TorqueRipple(ripple, 2.0)] if ripple else [])
    p = LinearRunup(system, spec)
    ring = run_exudyn_full(p, progress=False, bars="ring", rel_tol=tol, abs_tol=tol)
    per_bar = run_exudyn_full(p, progress=False, bars="per-bar", rel_tol=tol, abs_tol=tol)
    assert len(ring.meta["exudyn"].ring_connectors) == 2
    assert len(per_bar.meta["exudyn"].bar_connectors) == 124
    lat = np.sort(np.r_[1:108:6, 2:108:6, 4:108:6, 5:108:6])
    return (_relerr(ring.q[:, lat], per_bar.q[:, lat]), _relerr(ring.q[:, 3::6], per_bar.q[:, 3::6]),
            _relerr(ring.q, per_bar.q))


def test_ring_connectors_equal_the_per_bar_model_in_time(system):
    """Full model with one summed 6x6 connector per ring vs 124 bar connectors.

    * Constant speed (3000 rpm, unbalance): equal to 1e-8 at the default tolerance
      (measured: lateral 6e-10, all coordinates 4e-9).
    * Torque through the bars (a ramp with 2x ripple): the torsion agrees to 1e-8
      (measured 1.7e-9 at Newton rel/abs 1e-6, 2.9e-9 at 1e-8; before the per-bar
      axis-torque correction 2.2e-8 at 1e-6, 2.1e-9 at 1e-8).
    * Lateral motion during an acceleration: the bars' twist under the transmitted torque
      I_ring Omega' times the tilts. Without the per-bar axis-torque correction the
      per-bar form had a twist x tilt term the summed connector lacks (1.38e-6 at 45000
      rpm/s, 7.3e-7 at 22500, 1.53e-6 at dt 5e-5: not a time-step effect): Exudyn turns
      each bar's tangential force with the packet's frame, and its axial force pair sits
      at two markers the twist puts apart (a couple no bar has). With
      bar_axis_torque_correction: 3.5e-7 at dt 1e-4, 9.6e-8 at 5e-5 (the h^2 lag of the
      extrapolated correction), still proportional to Omega' (3.5e-7 -> 1.9e-7 at
      22500 rpm/s) and linear in the amplitude (1 and 10 g m unbalance: 3.50e-7, 3.52e-7).
    """
    const = SpeedRamp(3000.0, 1.0, from_rpm=3000.0)
    lat0, _, all0 = _ring_vs_per_bar(system, const, 1e-6)
    assert lat0 < 1e-8 and all0 < 1e-8, (lat0, all0)
    ramp = SpeedRamp(9000.0, 0.2)
    _, tor6, _ = _ring_vs_per_bar(system, ramp, 1e-6, ripple=50.0, duration=0.05)
    _, tor8, _ = _ring_vs_per_bar(system, ramp, 1e-8, ripple=50.0, duration=0.05)
    assert tor6 < 1e-8 and tor8 < 1e-8, (tor6, tor8)
    T = 0.01    # Omega' = a rpm/s from 3000 rpm (the Newton floor allows 3e-8 there)
    lat = [_ring_vs_per_bar(system, SpeedRamp(3000.0 + a * T, T, from_rpm=3000.0), 3e-8)[0]
           for a in (45000.0, 22500.0)]
    assert lat[0] < 6e-7 and lat[0] / lat[1] == pytest.approx(2.0, rel=0.15), lat
    lat10 = _ring_vs_per_bar(system, SpeedRamp(3450.0, T, from_rpm=3000.0), 3e-8, me=1e-2)[0]
    assert lat10 == pytest.approx(lat[0], rel=0.05), (lat10, lat[0])

