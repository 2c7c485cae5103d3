"""Machine + rotor coupled: two-mass analytic, stiff rotor = rigid, Exudyn = NumPy."""
import numpy as np
import pytest

from exudyn_rotor.machine import TorqueSupply, dol_for
from exudyn_rotor.machine.engines import (
    Drive,
    StartSpec,
    Structure,
    armature_weights,
    machine_from_model,
    run_numpy,
    run_start,
    structure_from_model,
)
from exudyn_rotor.machine.rigid import rigid_start
from exudyn_rotor.model.loader import load_model

BUNDLED = "models/squirrel_cage_rotor.toml"


@pytest.fixture(scope="module")
def model():
    return load_model(BUNDLED)


def test_torque_split_by_segment_length(model):
    w = armature_weights(model)
    assert list(w) == [6, 7, 8, 9, 10] and abs(sum(w.values()) - 1) < 1e-14
    # the bundled packet: faces half a pitch outside the end bodies, so equal shares
    assert np.allclose(list(w.values()), 0.2, atol=1e-12)


def test_two_mass_torque_step_matches_analytic():
    J1, J2, k, T0 = 2.0, 3.0, 4.0e5, 100.0
    st = Structure(M=np.diag([J1, J2]), C0=np.zeros((2, 2)), G=np.zeros((2, 2)),
                   K=np.array([[k, -k], [-k, k]]), Kc=np.zeros((2, 2)), w_torque=np.array([1.0, 0.0]),
                   w_speed=np.array([1.0, 0.0]), e=np.ones(2), n_rotor=2)
    drive = Drive(None, TorqueSupply(table_speed=(-1e9, 1e9), table_torque=(T0, T0)))
    wn = np.sqrt(k * (J1 + J2) / (J1 * J2))
    r = run_numpy(st, drive, StartSpec(duration=5 * 2 * np.pi / wn, dt=5e-3 / wn), progress=False)
    t = r.t
    tw_ref = k * T0 * J2 / (k * (J1 + J2)) * (1 - np.cos(wn * t))        # shaft torque
    tw = k * (r.q[:, 0] - r.q[:, 1])
    assert np.max(np.abs(tw - tw_ref)) < 1e-4 * np.max(tw_ref)
    assert np.max(np.abs(r.speed - (T0 / (J1 + J2) * t
                                    + J2 / (J1 + J2) * T0 * J2 / (k * (J1 + J2)) * wn * np.sin(wn * t)))) \
        < 1e-4 * T0 / (J1 + J2) * t[-1]
    assert abs(np.max(tw) / (T0 * J2 / (J1 + J2)) - 2.0) < 1e-4    # dynamic factor 2 of a step


@pytest.mark.parametrize("interrupt", [None, (0.15, 0.2)])
def test_very_stiff_rotor_equals_rigid_start(model, interrupt):
    from exudyn_rotor.machine import Interruption
    mach = machine_from_model(model)
    it = Interruption(*interrupt) if interrupt else None
    d = Drive(mach, dol_for(mach, interruption=it))
    st = structure_from_model(model, torsion_scale=1e3)
    a = run_numpy(st, d, StartSpec(0.3, 1e-4), progress=False)
    r = rigid_start(mach, dol_for(mach, interruption=it), st.J, 0.3, rtol=1e-10, atol=1e-10, n_out=3001)
    assert np.max(np.abs(np.interp(r.t, a.t, a.speed) - r.speed)) < 1e-4 * mach.sync_speed
    # the torque jumps at the switching instants: compare away from them (2 steps)
    far = np.ones(len(r.t), bool)
    for ts in (interrupt or ()):
        far &= np.abs(r.t - ts) > 2e-4
    err = np.abs(np.interp(r.t, a.t, a.torque) - r.torque)[far]
    assert np.max(err) < (1e-3 if interrupt is None else 3e-3) * np.max(np.abs(r.torque))


def _compare(model, duration, h=1e-4):
    mach = machine_from_model(model)
    d = Drive(mach, dol_for(mach, switch_angle_deg=30.0))
    sp = StartSpec(duration, h)
    a = run_start(model, d, sp, engine="numpy", progress=False)
    b = run_start(model, d, sp, engine="exudyn", progress=False)
    assert np.allclose(a.t, b.t, rtol=0, atol=1e-12)
    for x, y in ((a.speed, b.speed), (a.torque, b.torque), (a.coupling_torque, b.coupling_torque)):
        assert np.max(np.abs(x - y)) < 1e-6 * np.max(np.abs(x))
    bars = slice(0, a.q.shape[1] - 1)
    assert np.max(np.abs(a.q[:, bars] - b.q[:, bars])) < 1e-6 * np.max(np.abs(a.q[:, bars]))


def test_exudyn_equals_numpy_dol_first_tenth_second(model):
    _compare(model, 0.1)


@pytest.mark.slow
def test_exudyn_equals_numpy_whole_dol_start(model):
    _compare(model, 3.2)          # through to synchronous speed (the start is ~2.9 s)


def test_exudyn_linear_equals_numpy(model):
    from exudyn_rotor.machine.engines import load_from_model
    from exudyn_rotor.machine.exudyn_linear import run_exudyn_linear
    mach = machine_from_model(model)
    d = Drive(mach, dol_for(mach, switch_angle_deg=60.0))
    st = structure_from_model(model, load=load_from_model(model))
    sp = StartSpec(0.2, 1e-4)
    a = run_numpy(st, d, sp, progress=False)
    b = run_exudyn_linear(st, d, sp, progress=False)
    for x, y in ((a.speed, b.speed), (a.torque, b.torque), (a.coupling_torque, b.coupling_torque), (a.q, b.q)):
        assert np.max(np.abs(x - y)) < 1e-6 * np.max(np.abs(x))


def test_numpy_spectral_path_equals_the_lu_path():
    """The NumPy engine's decoupled-coordinates step (machine.spectral) is exact algebra: the
    same start as the per-step LU factorisation, bundled rotor with its load, to round-off."""
    from exudyn_rotor.assembly.system import assemble
    from exudyn_rotor.machine.engines import load_from_model
    m = load_model(BUNDLED)
    st = structure_from_model(m, system=assemble(m), load=load_from_model(m))
    mach = machine_from_model(m)
    d = Drive(mach, dol_for(mach, switch_angle_deg=30.0))
    a = run_numpy(st, d, StartSpec(0.05, 1e-4), progress=False, method="lu")
    d = Drive(mach, dol_for(mach, switch_angle_deg=30.0))
    b = run_numpy(st, d, StartSpec(0.05, 1e-4), progress=False, method="spectral")
    assert b.meta["method"] == "spectral" and a.meta["method"] == "lu"
    assert np.max(np.abs(a.speed - b.speed)) < 1e-7 * np.max(np.abs(a.speed))
    assert np.max(np.abs(a.torque - b.torque)) < 1e-7 * np.max(np.abs(a.torque))
    assert np.max(np.abs(a.q - b.q)) < 1e-7 * np.max(np.abs(a.q))
    assert np.max(np.abs(a.coupling_torque - b.coupling_torque)) < 1e-7 * np.max(np.abs(a.coupling_torque))


def _static_lateral_deflection(model, node=8, size=1e-5):
    """Paper-coordinate static deflection of the bearing-supported shaft under a lateral
    force at ``node`` (v and w), scaled to ``size`` [m or rad] at its largest."""
    from exudyn_rotor.assembly.system import assemble
    from exudyn_rotor.model.schema import dof_index
    K = assemble(model).K
    lat = np.array([dof_index(nd, k) for nd in range(1, model.n_nodes + 1) for k in ("v", "w", "theta", "psi")])
    f = np.zeros(K.shape[0])
    f[dof_index(node, "v")], f[dof_index(node, "w")] = 1.0, 0.5
    x = np.linalg.solve(K[np.ix_(lat, lat)], f[lat])
    q0 = np.zeros(K.shape[0])
    q0[lat] = x * (size / np.max(np.abs(x)))
    return q0, lat


def test_exudyn_equals_numpy_with_a_lateral_deflection(model):
    """A DOL start from a lateral deflection: the start torque flows through the armature
    couplings (Exudyn connectors) and the FE shaft (torques on the spin coordinate c) while
    the rotor vibrates laterally. The NumPy engine's linear equations have every torque act
    about its body's own axis; Exudyn, uncorrected, gave a body its torque times the relative
    tilt to its neighbour (connectors turn their moment with marker 0's frame) as a lateral
    moment: 7.3e-5 of the lateral motion here; with the run-up's own-axis correction 2.8e-6."""
    q0, lat = _static_lateral_deflection(model)
    mach = machine_from_model(model)
    sp = StartSpec(0.1, 1e-4)
    r = {}
    for eng in ("numpy", "exudyn"):
        d = Drive(mach, dol_for(mach, switch_angle_deg=30.0))
        r[eng] = run_start(model, d, sp, engine=eng, progress=False, q0=q0)
    a, b = r["numpy"], r["exudyn"]
    for x in (a, b):
        assert np.max(np.abs(x.q[0, :len(q0)] - q0)) == 0.0
    # the lateral motion is a vibration of the order of the deflection, not a rest
    la, lb = a.q[:, lat], b.q[:, lat]
    assert np.max(np.abs(la[-1] - q0[lat])) > 0.1 * np.max(np.abs(q0))
    assert np.max(np.abs(la - lb)) < 1e-5 * np.max(np.abs(la))
    for x, y in ((a.speed, b.speed), (a.torque, b.torque), (a.coupling_torque, b.coupling_torque)):
        assert np.max(np.abs(x - y)) < 1e-6 * np.max(np.abs(x))


def test_initial_displacement_refused_when_wrong():
    from exudyn_rotor.machine.engines import initial_displacement
    st = Structure(M=np.eye(3), C0=np.zeros((3, 3)), G=np.zeros((3, 3)), K=np.zeros((3, 3)),
                   Kc=np.zeros((3, 3)), w_torque=np.ones(3) / 3, w_speed=np.ones(3) / 3, e=np.ones(3), n_rotor=2)
    assert list(initial_displacement(st, None)) == [0.0, 0.0, 0.0]
    assert list(initial_displacement(st, [1.0, 2.0])) == [1.0, 2.0, 0.0]
    for bad in ([1.0], [1.0, np.nan], [1.0, 2.0, 3.0, 4.0]):
        with pytest.raises(ValueError, match="q0"):
            initial_displacement(st, bad)


def test_per_bar_and_ring_bars_agree_with_heavy_rings(model):
    """The end bars carry the rings' inertia torque: with 30x the rings' inertia (the
    bundled rotor's bars otherwise carry little) a DOL start from a lateral deflection,
    0.1 s, Exudyn with one connector per bar vs one summed 6x6 connector per ring, and
    both vs NumPy (largest lateral difference / largest lateral motion). Measured before
    the per-bar axis-torque correction: per-bar vs ring 1.4e-5, per-bar vs numpy 1.5e-5
    (the bars' forces turned with the packet's frame and their axial pairs' twist
    couple); with it 2.9e-9 and 2.0e-6 (ring vs numpy 2.0e-6: the one-step lag of the
    extrapolated corrections)."""
    import dataclasses
    heavy = load_model(BUNDLED)
    heavy.rings = [dataclasses.replace(r, I_P=30 * r.I_P, I_0P=30 * r.I_0P) for r in heavy.rings]
    q0, lat = _static_lateral_deflection(heavy)
    mach = machine_from_model(heavy)
    sp = StartSpec(0.1, 1e-4)
    r = {}
    for key, eng, kw in (("numpy", "numpy", {}), ("per-bar", "exudyn", {"bars": "per-bar"}),
                         ("ring", "exudyn", {"bars": "ring"})):
        r[key] = run_start(heavy, Drive(mach, dol_for(mach, switch_angle_deg=30.0)), sp, engine=eng,
                           progress=False, q0=q0, **kw)
    la = r["numpy"].q[:, lat]
    scale = np.max(np.abs(la))

    def rel(a, b):
        return np.max(np.abs(r[a].q[:, lat] - r[b].q[:, lat])) / scale

    assert np.max(np.abs(la[-1] - q0[lat])) > 0.1 * np.max(np.abs(q0))
    assert rel("per-bar", "ring") < 1e-7, rel("per-bar", "ring")
    assert rel("per-bar", "numpy") < 5e-6 and rel("ring", "numpy") < 5e-6, (rel("per-bar", "numpy"),
                                                                         rel("ring", "numpy"))
