"""The angular-acceleration stiffness term Omega' K_acc (ROSS's ``Ksdt``) in every run-up engine.

References:
* ROSS 2.3 (``import ross``; skipped when absent): its matrices M, K, C, G and ``Ksdt`` of
  Friswell Example 5.9.1 (through tests/ross_bridge.py, shear off: ROSS's ``Kst`` has the
  Rayleigh coefficients), stepped with the textbook trapezoidal Newmark rule written
  here (ROSS's own ``newmark`` starts from a zero acceleration instead of M^-1 f(0)),
  and ROSS's own ``Rotor.integrate_system`` at the accuracy that start allows.
* A rigid disk off-centre on a massless pinned-pinned Euler-Bernoulli shaft during a
  constant acceleration (tests/rigid_disk_reference.py): its exact rigid-body equations
  from Euler's law, integrated with solve_ivp at rtol 1e-11, with the spin driven by a
  torque about the disk's own axis ("body"), about the fixed axis ("inertial") or by a
  prescribed spin angle ("gimbal", psi first), and their hand linearisations.

Found (numbers in the tests): the Omega' term depends on how the spin is driven. A torque
about the body's own axis (a motor's, or a shaft's torsional moment) cancels it: the
equations WITHOUT the term are the exact ones (1e-10). ``omega_dot_term=True`` is the
prescribed-gimbal-angle case; ROSS 2.3's Ksdt has the opposite sign of that and matches no
drive (it differs from all three by >= 3e-2 on the disk).
"""
import numpy as np
import pytest

import rigid_disk_reference as RD
from exudyn_rotor import assemble, load_model, model_from_dict
from exudyn_rotor.assembly.acceleration import acceleration_stiffness
from exudyn_rotor.analysis.response import Unbalance
from exudyn_rotor.runup import LinearRunup, RunupSpec, SpeedRamp, integrate_newmark, run_runup

from conftest import ROOT

RAMP = dict(to_rpm=4000.0, ramp_time=0.1)
UNB = [Unbalance(3, 1e-3, 0.0), Unbalance(5, 2e-3, 90.0)]


def _relerr(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def friswell():
    m = load_model(ROOT / "models" / "plain" / "friswell_5_9_1.toml")
    m.shaft.shear = False
    return m, assemble(m)


def _spec(term, duration=0.08, dt=5e-5, dist="equal"):
    return RunupSpec(SpeedRamp(**RAMP), duration=duration, dt=dt, unbalances=UNB, omega_dot_term=term,
                     drive_distribution=dist)


def _newmark(M, C1, G, K, Ks, prob, term):
    """Textbook trapezoidal Newmark (beta 1/4, gamma 1/2) of
    M q'' + (C1 + Omega G) q' + (K + Omega' Ks) q = f, from rest with a0 = M^-1 f(0)."""
    d, h = prob.spec.drive, prob.spec.dt
    f = lambda t: prob.force(t, d.omega(t), d.omega_dot(t), d.angle(t))   # noqa: E731
    n = M.shape[0]
    q, v = np.zeros(n), np.zeros(n)
    a = np.linalg.solve(M, f(0.0))
    out = [q]
    for i in range(1, prob.n_steps + 1):
        t = i * h
        C = C1 + d.omega(t) * G
        K1 = K + (d.omega_dot(t) * Ks if term else 0.0)
        S = 4 / h ** 2 * M + 2 / h * C + K1
        r = f(t) + M @ (4 / h ** 2 * q + 4 / h * v + a) + C @ (2 / h * q + v)
        q1 = np.linalg.solve(S, r)
        a1 = 4 / h ** 2 * (q1 - q) - 4 / h * v - a
        v = v + h / 2 * (a + a1)
        q, a = q1, a1
        out.append(q)
    return np.array(out)


@pytest.fixture(scope="module")
def ross_rotor(friswell):
    import ross_bridge as rb
    rs = rb.import_ross()
    return rs, rb, rb.build_ross_rotor(rs, friswell[0])


def _ross_matrices(rb, rotor, m):
    """ROSS's M, C, G, K and Ksdt of the rotor in our DOF order."""
    p = rb.ross_permutation(m.n_nodes)
    return [np.asarray(A)[np.ix_(p, p)] for A in (rotor.M(), rotor.C(0.0), rotor.G(), rotor.K(0.0), rotor.Ksdt())]


@pytest.mark.crosscheck
def test_acceleration_stiffness_and_ross_ksdt(friswell, ross_rotor):
    """Same rows/columns as ROSS's Ksdt; ROSS's sign is the opposite (see the module
    exudyn_rotor.assembly.acceleration); sign='ross' reproduces it exactly."""
    rs, rb, rotor = ross_rotor
    m, s = friswell
    Kr = np.asarray(rotor.Ksdt())
    tol = 1e-12 * np.max(np.abs(Kr))
    assert np.max(np.abs(rb.to_ross_order(acceleration_stiffness(s.G, "ross")) - Kr)) <= tol
    assert np.max(np.abs(rb.to_ross_order(acceleration_stiffness(s.G)) + Kr)) <= tol


@pytest.mark.crosscheck
@pytest.mark.parametrize("engine", ["numpy", "exudyn-linear", "exudyn-full"])
@pytest.mark.parametrize("term", ["ross", False], ids=["ross_Ksdt_on", "Ksdt_off"])
def test_runup_with_and_without_the_term_matches_ross(friswell, ross_rotor, engine, term):
    """Friswell 5.9.1 through an acceleration of 4000 rpm in 0.1 s, against ROSS's M, C,
    G, K and Ksdt (its sign: term='ross') stepped by the textbook Newmark rule.

    exudyn-full (rigid disks, true rotation) with the drive spread by inertia (no torsional
    vibration, whose Omega + phi' modulation of the gyroscopics the linear references
    lack): measured 7.0e-7 with and without Ksdt (the Newton tolerance 1e-8 and the
    disks' true large rotation); the linear engines 1e-11."""
    rs, rb, rotor = ross_rotor
    m, s = friswell
    dist, kw = "equal", {}
    if engine == "exudyn-full":
        dist, kw = "inertia", dict(bars="ring", rel_tol=1e-8, abs_tol=1e-8)
    prob = LinearRunup(s, _spec(term, dist=dist))
    mats = _ross_matrices(rb, rotor, m)
    ref = _newmark(*mats, prob, bool(term))
    other = _newmark(*mats, prob, not term)
    r = run_runup(s, _spec(term, dist=dist), engine=engine, progress=False, **kw)
    lat = [6 * (nd - 1) + d for nd in (3, 5) for d in (1, 2, 4, 5)]
    err = _relerr(r.q[:, lat], ref[:, lat])
    effect = _relerr(other[:, lat], ref[:, lat])
    assert effect > 20 * max(err, 1e-6), (err, effect)     # the term matters here ...
    assert err < 1e-5, (err, effect)                        # ... and we match ROSS with it
    if engine == "exudyn-full":
        assert np.max(np.abs(r.q[:, 3::6])) < 1e-6          # no torsional vibration


def test_full_model_under_torsional_vibration_has_the_true_spin_gyroscopics(friswell):
    """Friswell 5.9.1 driven on node 1 (the default): the ramp's torque step twists the
    shaft (0.14 rad), and the full model's rigid disks spin at Omega + phi_d'. Reference: the
    textbook Newmark step of the linear equations with the disks' own G blocks scaled by
    Omega + phi_d'(t) (phi_d' taken from the NumPy engine: the lateral motion does not feed
    back into the torsion to first order). Measured: 8.4e-5 against it, 3.6e-3 against the
    linear equations (Omega only); before the Omega' object removed each disk's own term at
    its true spin acceleration (a torque through the shaft acting on the spin coordinate
    only), the full model was 9.1e-3 away from this reference."""
    m, s = friswell
    spec = RunupSpec(SpeedRamp(**RAMP), duration=0.08, dt=5e-5, unbalances=UNB)
    prob = LinearRunup(s, spec)
    lin = run_runup(s, spec, engine="numpy", progress=False)
    full = run_runup(s, spec, engine="exudyn-full", progress=False, rel_tol=1e-8, abs_tol=1e-8)
    assert np.max(np.abs(lin.q[:, 3::6])) > 0.1                   # the shaft does twist
    Gd = s.parts["disks"].G
    blocks = []
    for d in m.disks:
        B = np.zeros_like(Gd)
        sl = slice(6 * (d.node - 1), 6 * d.node)
        B[sl, sl] = Gd[sl, sl]
        blocks.append((B, lin.v[:, 6 * (d.node - 1) + 3]))
    dr, h = spec.drive, spec.dt
    M, K, C0 = s.M, s.K, s.D + s.D_int
    n = M.shape[0]
    q, v = np.zeros(n), np.zeros(n)
    a = np.linalg.solve(M, prob.force(0.0, dr.omega(0.0), dr.omega_dot(0.0), dr.angle(0.0)))
    ref = [q]
    for i in range(1, prob.n_steps + 1):
        t = i * h
        C = C0 + dr.omega(t) * s.G + sum(w[i] * B for B, w in blocks)
        S = 4 / h ** 2 * M + 2 / h * C + K
        r = prob.force(t, dr.omega(t), dr.omega_dot(t), dr.angle(t)) + M @ (4 / h ** 2 * q + 4 / h * v + a) \
            + C @ (2 / h * q + v)
        q1 = np.linalg.solve(S, r)
        a1 = 4 / h ** 2 * (q1 - q) - 4 / h * v - a
        v = v + h / 2 * (a + a1)
        q, a = q1, a1
        ref.append(q)
    ref = np.array(ref)
    lat = [6 * (nd - 1) + k for nd in (3, 5) for k in (1, 2, 4, 5)]
    err = _relerr(full.q[:, lat], ref[:, lat])
    effect = _relerr(lin.q[:, lat], ref[:, lat])
    assert err < 2e-4 and effect > 20 * err, (err, effect)


@pytest.mark.parametrize("term", [False, True], ids=["term_off", "term_on"])
def test_full_cage_model_omega_dot_term_equals_numpy(default_model, term):
    """The bundled cage rotor (armature bodies, rings on bars and couplings), 0 -> 9000 rpm
    in 0.05 s, drive spread by inertia: exudyn-full equals the NumPy engine with and
    without the term (measured 4.1e-6 .. 5.0e-6; before the Omega' object: 2.4e-4 without
    and 2.3e-3 with the term); the term itself changes the response by 2.4e-3 .. 2.8e-3."""
    s = assemble(default_model)
    kw = dict(duration=0.03, dt=5e-5, unbalances=[Unbalance(8, 1e-3)], drive_distribution="inertia")
    spec = RunupSpec(SpeedRamp(9000.0, 0.05), omega_dot_term=term, **kw)
    lin = run_runup(s, spec, engine="numpy", progress=False)
    other = run_runup(s, RunupSpec(SpeedRamp(9000.0, 0.05), omega_dot_term=not term, **kw),
                      engine="numpy", progress=False)
    full = run_runup(s, spec, engine="exudyn-full", progress=False, rel_tol=1e-8, abs_tol=1e-8)
    for nd in (3, 8, 17):
        i = [6 * (nd - 1) + k for k in (1, 2, 4, 5)]
        err, effect = _relerr(full.q[:, i], lin.q[:, i]), _relerr(other.q[:, i], lin.q[:, i])
        assert err < 2e-5 and effect > 50 * err, (nd, err, effect)


@pytest.mark.slow
@pytest.mark.crosscheck
def test_numpy_engine_against_ross_integrate_system(friswell, ross_rotor):
    """ROSS's own integrator (speed array -> accel = gradient of speed, its Ksdt on)."""
    rs, rb, rotor = ross_rotor
    m, s = friswell
    spec = _spec("ross")
    prob = LinearRunup(s, spec)
    d = spec.drive
    t = np.arange(prob.n_steps + 1) * spec.dt
    F = np.array([prob.force(x, d.omega(x), d.omega_dot(x), d.angle(x)) for x in t])
    p = rb.ross_permutation(m.n_nodes)
    Fr = np.zeros_like(F)
    Fr[:, p] = F
    _, y = rotor.integrate_system(np.array([d.omega(x) for x in t]), Fr, t)
    r = integrate_newmark(prob, progress=False)
    lat = [6 * (nd - 1) + k for nd in (3, 5) for k in (1, 2)]
    # ROSS starts from a zero acceleration (we from M^-1 f(0)): a start transient of ~h^2 a0
    assert _relerr(r.q[:, lat], y[:, p][:, lat]) < 1e-3


# ---- a rigid disk on a massless shaft: exact equations (tests/rigid_disk_reference.py) --
E, D_SH, L_SH, A_DISK = 2.1e11, 0.03, 0.5, 0.15
M_D, IP, ID = 10.0, 0.5, 0.25
DISK_RAMP = SpeedRamp(6000.0, 0.06)
DISK_UNB = Unbalance(2, 1e-3, 30.0)
ME_SMALL = 1e-9        # the exact equations at a tiny unbalance: nonlinearity ~1e-9


def _disk_model():
    d = {"model": {"name": "offset_disk"},
         "shaft": {"node_x": [0.0, A_DISK, L_SH], "outer_diameter": [D_SH, D_SH],
                   "material": {"E": E, "nu": 0.3, "rho": 1e-4}},
         "disk": [{"node": 2, "mass": M_D, "polar_inertia": IP, "diametral_inertia": ID}],
         "bearing": [{"name": "a", "node": 1, "k_v": 1e12, "k_w": 1e12, "k_u": 1e12},
                     {"name": "b", "node": 3, "k_v": 1e12, "k_w": 1e12}]}
    return model_from_dict(d, source="<offset_disk>")


def _disk_args(t):
    Kc = RD.condensed_beam(E, D_SH, L_SH, A_DISK)
    d = DISK_RAMP
    return (Kc, M_D, IP, ID, d.omega, d.omega_dot, d.angle, ME_SMALL, np.radians(DISK_UNB.phase_deg), t)


DISK_T = np.linspace(0.0, 0.06, 601)       # = the engines' saved times (dt 1e-5, every 10th)


@pytest.fixture(scope="module")
def disk_exact():
    """(v, psi, w, theta) of the exact rigid disk per drive, scaled to DISK_UNB's m e."""
    return {d: RD.nonlinear(d, *_disk_args(DISK_T)) * (DISK_UNB.me / ME_SMALL) for d in RD.DRIVES}


def test_rigid_disk_hand_linearisations_match_the_exact_equations(disk_exact):
    """Each drive's exact equations vs its hand linearisation (module docstring of
    rigid_disk_reference): measured 2.9e-10 (body), 1.6e-10 (inertial), 1.7e-10 (gimbal);
    the three drives differ from one another by 3e-2 .. 6e-2, ROSS's sign by >= 3e-2."""
    lin = {c: RD.linear(c, *_disk_args(DISK_T)) * (DISK_UNB.me / ME_SMALL) for c in RD.LINEAR_TERMS}
    for d in RD.DRIVES:
        ref = disk_exact[d]
        assert _relerr(lin[d], ref) < 1e-8, d
        for c in RD.LINEAR_TERMS:
            if c != d:
                assert _relerr(lin[c], ref) > 1e-2, (d, c)


@pytest.mark.parametrize("engine", ["numpy", "exudyn-linear", "exudyn-full"])
@pytest.mark.parametrize("term, drive", [(False, "body"), (True, "gimbal")], ids=["term_off", "term_on"])
def test_offset_disk_engines_against_the_exact_rigid_disk(disk_exact, engine, term, drive):
    """Every engine through the acceleration against the exact rigid disk: without the
    term = a torque about the disk's own axis, with it = a prescribed gimbal spin angle.
    Measured 1.9e-5 .. 2.1e-5 (the trapezoidal step at 1e-5 s) against the right drive,
    >= 3e-2 against the others. exudyn-full with the drive spread by inertia (the default
    drive on node 1 twists the shaft, whose Omega + phi' the linear equations lack).
    exudyn-linear: 1.4e-4, its Newton iteration on this ill-conditioned model (bearings
    1e12 N/m on ~1e-8 kg shaft nodes; 8e-4 with the modified Newton of the default)."""
    s = assemble(_disk_model())
    spec = RunupSpec(DISK_RAMP, duration=0.06, dt=1e-5, unbalances=[DISK_UNB], omega_dot_term=term,
                     save_every=10, drive_distribution="inertia" if engine == "exudyn-full" else "equal")
    kw = {"exudyn-linear": {"rel_tol": 1e-10, "abs_tol": 1e-12, "jacobian_per_step": True}, "exudyn-full": {"rel_tol": 1e-10, "abs_tol": 1e-12}}
    r = run_runup(s, spec, engine=engine, progress=False, **kw.get(engine, {}))
    assert np.allclose(r.t, DISK_T, rtol=0, atol=1e-12)
    q = r.q[:, [6 + 1, 6 + 5, 6 + 2, 6 + 4]]        # node 2: v, psi, w, theta
    err = _relerr(q, disk_exact[drive])
    for other in RD.DRIVES:
        if other != drive:
            assert _relerr(q, disk_exact[other]) > 100 * err, (other, err)
    assert err < (2e-4 if engine == "exudyn-linear" else 5e-5), err


@pytest.mark.crosscheck
def test_ross_ksdt_on_the_rigid_disk(disk_exact):
    """ROSS's own matrices of the disk rotor (Newmark as above): without Ksdt they are the
    exact equations of a torque about the disk's own axis (measured 2e-5, the step);
    with Ksdt they match none of the three drives (>= 3e-2) but our sign="ross"
    linearisation (ROSS's Ksdt = -K_acc: opposite to the prescribed-spin derivation)."""
    import ross_bridge as rb
    rs = rb.import_ross()
    m = _disk_model()
    s = assemble(m)
    rotor = rb.build_ross_rotor(rs, m)
    spec = RunupSpec(DISK_RAMP, duration=0.06, dt=1e-5, unbalances=[DISK_UNB])
    prob = LinearRunup(s, spec)
    mats = _ross_matrices(rb, rotor, m)
    idx = [6 + 1, 6 + 5, 6 + 2, 6 + 4]
    off = _newmark(*mats, prob, False)[::10][:, idx]
    on = _newmark(*mats, prob, True)[::10][:, idx]
    assert _relerr(off, disk_exact["body"]) < 5e-5
    for d in RD.DRIVES:
        assert _relerr(on, disk_exact[d]) > 1e-2, d
    ross_lin = RD.linear("ross", *_disk_args(DISK_T)) * (DISK_UNB.me / ME_SMALL)
    assert _relerr(on, ross_lin) < 5e-5


@pytest.mark.parametrize("term", [False, True], ids=["term_off", "term_on"])
def test_full_cage_model_armature_drive_equals_numpy(default_model, term):
    """The bundled cage rotor driven on the five armature bodies (the default drive: the
    torque reaches the rest of the rotor through the shaft, the armature couplings and the
    rings' bars). Exudyn's RigidBodySpringDamper turns a transmitted torque with its marker
    0's frame, so a coupling carrying tau gave the neighbouring body tau x (relative tilt):
    1.0e-4 .. 2.4e-4 from the NumPy engine at every dt, 1.6e-4 .. 3.8e-4 with the couplings'
    markers swapped (a linear reference with that term added matched the old full model to
    1e-5). With the torques about each body's own axis (axis_torque_correction): measured
    5.8e-6 .. 2.7e-5 at dt 2.5e-5 (1.2e-5 .. 7e-5 at 5e-5: the per-step lag of the
    correction under the start's torsional vibration)."""
    s = assemble(default_model)
    kw = dict(duration=0.03, dt=2.5e-5, unbalances=[Unbalance(8, 1e-3)])
    spec = RunupSpec(SpeedRamp(9000.0, 0.05), omega_dot_term=term, **kw)
    lin = run_runup(s, spec, engine="numpy", progress=False)
    full = run_runup(s, spec, engine="exudyn-full", progress=False, rel_tol=1e-8, abs_tol=1e-8)
    assert np.max(np.abs(lin.v[:, 3::6])) > 1.0        # the drive does excite torsion
    for nd in (3, 6, 8, 10, 17):
        i = [6 * (nd - 1) + k for k in (1, 2, 4, 5)]
        err = _relerr(full.q[:, i], lin.q[:, i])
        assert err < 4e-5, (nd, err)


def _connector_rhs(marker0_on_b: bool, tilts, dphi, kt):
    """Exudyn's generalized forces (ODE2 RHS, Exudyn order X Y Z a b c per node) of two
    rigid bodies on one RigidBodySpringDamper with a torsional spring only."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    markers = []
    for z, (a, b), c in ((0.0, tilts[0], 0.0), (0.3, tilts[1], dphi)):
        nd = mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=[0, 0, z, 0, 0, 0],
                                              initialCoordinates=[0, 0, 0, a, b, c]))
        body = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=nd, mass=1.0, inertia=[1, 1, 1, 0, 0, 0]))
        markers.append(mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body, localPosition=[0, 0, 0.15 - z])))
    mbs.AddObject(ii.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=markers[::-1] if marker0_on_b else markers, stiffness=np.diag([0, 0, 0, 0, 0, kt]),
        damping=np.zeros((6, 6)), useIntrinsicFormulation=False))
    mbs.Assemble()
    sim = exu.MainSolverStatic()
    sim.InitializeSolver(mbs, exu.SimulationSettings())
    sim.ComputeODE2RHS(mbs)
    return np.asarray(sim.GetSystemResidual())


@pytest.mark.parametrize("marker0_on_b", [False, True], ids=["a_first", "b_first"])
def test_axis_torque_correction_is_exudyns_connector_moment(marker0_on_b):
    """The correction's pattern from Exudyn itself: two rigid bodies (paper nodes 1, 2) on
    a torsional RigidBodySpringDamper, tilted (theta, psi) and twisted by dphi. Without the
    correction the body of marker 1 gets tau about the other body's axis (Q_theta =
    tau psi_other, Q_psi = tau (theta_own - theta_other)); with tau times
    axis_torque_correction each body gets the torque about its own axis (Q_theta =
    tau psi_own, Q_psi = 0), in both marker orders, to second order in the tilts."""
    from exudyn_rotor.exudyn_build.mapping import block_permutation
    from exudyn_rotor.runup.exudyn_full import axis_torque_correction
    kt, dphi = 1e4, 1e-2
    tilts = [(2e-3, -1e-3), (-5e-4, 1.5e-3)]          # (theta, psi) = Exudyn (a, b)
    f = _connector_rhs(marker0_on_b, tilts, dphi, kt)
    q = np.zeros(12)                                   # paper order, 2 nodes
    q[[4, 5]], q[[10, 11]], q[9] = tilts[0], tilts[1], dphi
    P = block_permutation(2)
    tau = {1: kt * dphi, 2: -kt * dphi}               # the torque on each node's body
    a_nd, b_nd = (2, 1) if marker0_on_b else (1, 2)
    f_corr = f - P @ (tau[b_nd] * axis_torque_correction(a_nd, b_nd, 12)) @ q
    body_axis = np.zeros(12)                           # paper order: Q_theta = tau psi_own
    for nd in (1, 2):
        body_axis[6 * (nd - 1) + 3] = tau[nd]
        body_axis[6 * (nd - 1) + 4] = tau[nd] * q[6 * (nd - 1) + 5]
    ref = P @ body_axis
    tilt_rows = [3, 4, 9, 10]                          # Exudyn a, b of both nodes
    assert np.max(np.abs(f[tilt_rows] - ref[tilt_rows])) > 0.2          # old: about the other axis
    # measured 6.2e-5 N m (second order: tau tilt^2 ~ 4e-4 N m) against corrections of 0.1-0.25
    assert np.max(np.abs(f_corr[tilt_rows] - ref[tilt_rows])) < 5e-4, (f_corr, ref)


def test_per_bar_axis_torque_correction_is_exudyns_bar_connector():
    """The per-bar form (one RigidBodySpringDamper per end bar, marker 0 on the packet,
    marker 1 on the ring) carries a twist as the bars' tangential forces and axial moments,
    which Exudyn turns with the packet's frame, and its bars' axial force pairs act at two
    markers the twist puts apart (a couple on the packet). Exudyn's own generalized forces
    of the bundled rotor, their twist x tilt part (f(twist + tilt) - f(twist) - f(tilt) +
    f(0)): on the rings' and packets' tilt rows the per-bar form differed from the summed
    ring connector by 16 .. 57 N m (rings) and 217 .. 768 N m (packets) (the old engines,
    no per-bar correction); with tau_B times bar_axis_torque_correction (and the ring form
    with axis_torque_correction) measured 0.02 .. 0.62 N m apart (the bars' bending
    springs' second-order terms), every other row as close."""
    import exudyn as exu
    from exudyn_rotor.exudyn_build.build import build_exudyn, finalize_mapping
    from exudyn_rotor.exudyn_build.items import ring_stiffness
    from exudyn_rotor.runup.exudyn_full import axis_torque_correction, bar_axis_torque_correction
    model = load_model(ROOT / "models" / "squirrel_cage_rotor.toml")
    n = model.n_dof
    rng = np.random.default_rng(1)
    tilt, tw = np.zeros(n), np.zeros(n)
    for nd in range(1, model.n_nodes + 1):
        tilt[6 * (nd - 1) + 4:6 * (nd - 1) + 6] = rng.uniform(-2e-3, 2e-3, 2)
    sides = model.end_bars.sides
    for s, x in zip(sides, (1e-3, -0.7e-3)):
        tw[6 * (s.ring_node - 1) + 3] = x

    def mixed(bars):
        ex = build_exudyn(model, speed_rpm=0.0, bars=bars)
        finalize_mapping(ex)
        sim = exu.MainSolverStatic()
        sim.InitializeSolver(ex.mbs, exu.SimulationSettings())
        out = np.zeros(n)
        for q, sgn in ((tw + tilt, 1.0), (tw, -1.0), (tilt, -1.0), (0.0 * tw, 1.0)):
            ex.mbs.systemData.SetODE2Coordinates(list(ex.to_exudyn(q)),
                                                 configuration=exu.ConfigurationType.Current)
            sim.ComputeODE2RHS(ex.mbs)
            out += sgn * ex.to_paper(np.asarray(sim.GetSystemResidual()))
        return out

    fp, fr = mixed("per-bar"), mixed("ring")
    cp, cr = fp.copy(), fr.copy()
    for s in sides:
        K6, a, b, _ = ring_stiffness(model, s.side)
        tau_b = -(K6[3] @ (tw[6 * (b - 1):6 * b] - tw[6 * (a - 1):6 * a]))
        cp -= tau_b * bar_axis_torque_correction(model, s.side, n) @ tilt
        cr -= tau_b * axis_torque_correction(a, b, n) @ tilt
    rows = [6 * (nd - 1) + k for s in sides for nd in (s.packet_node, s.ring_node) for k in (4, 5)]
    assert np.min(np.abs(fp[rows] - fr[rows])) > 10.0, (fp[rows], fr[rows])
    assert np.max(np.abs(cp[rows] - cr[rows])) < 1.0, (cp[rows], cr[rows])
    assert np.max(np.abs(cp - cr)) < 1.0
    assert np.max(np.abs(cr[rows] - fr[rows])) > 30.0          # the corrections are not small
