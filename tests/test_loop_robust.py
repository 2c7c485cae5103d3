"""Issue 9: the guarded base fit, subspace pairing, forward selection, support localisation.

The "measured" data come from tests/independent_model.py (a second implementation of the
paper's M, G, K written without the project's assembly) solved with scipy's eigh here,
not from loop/synthetic.py: the expected values (true p, true effects) are what this file
puts into the independent model.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent))
import independent_model as im  # noqa: E402

from exudyn_rotor.loop.basefit import guarded_base_fit, sorted_groups  # noqa: E402
from exudyn_rotor.loop.diagnosis import diagnose  # noqa: E402
from exudyn_rotor.loop.measured import MeasuredData, MeasuredMode, sensor_indices  # noqa: E402
from exudyn_rotor.loop.pairing import pair_modes  # noqa: E402
from exudyn_rotor.loop.report import build_report  # noqa: E402
from exudyn_rotor.loop.sensitivity import CachedAssembler  # noqa: E402
from exudyn_rotor.loop.updating import Problem  # noqa: E402
from exudyn_rotor.analysis.modal import solve_modes  # noqa: E402
from exudyn_rotor.assembly.system import assemble  # noqa: E402
from exudyn_rotor.model.schema import Disk  # noqa: E402

SENSOR_NODES = (1, 4, 6, 9, 12, 15, 16)   # not the synthetic generator's set


def _sensors(model):
    nodes = list(SENSOR_NODES) + [r.node for r in model.rings]
    return [(nd, d) for nd in nodes for d in ("v", "w", "phi")]


def _data(M, K, model, seed, noise=1e-3, shapes=True, f_max=4000.0, n_model_dof=None):
    """Measured modes of (M, K) (standstill): f with relative noise, shapes at sensors."""
    w2, X = sla.eigh(K, M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    rng = np.random.default_rng(seed)
    sens = _sensors(model)
    idx = sensor_indices(sens)
    keep = [k for k in range(len(f)) if 1.0 < f[k] <= f_max]
    modes, cols = [], []
    for j, k in enumerate(keep):
        modes.append(MeasuredMode(label=str(j + 1),
                                  frequency_hz=float(f[k] * (1 + noise * rng.standard_normal())),
                                  std_hz=float(noise * f[k]), speed_rpm=0.0, character=None))
        x = X[idx, k].astype(complex)
        amp = np.abs(x).max() or 1.0
        cols.append((x + 0.02 * amp * rng.standard_normal(len(idx))) * np.exp(1j * rng.uniform(0, 6)))
    return MeasuredData(source=Path(f"<independent seed {seed}>"), modes=modes, sensors=sens,
                        shapes=np.column_stack(cols) if shapes else None), f[keep]


def _with_p(model, p):
    m = model.copy()
    m.p = np.asarray(p, float)
    return m


# ------------------------------------------------------------------ base-fit guard
def test_wrong_pair_injected_does_not_move_p(default_model):
    p_true = np.asarray(default_model.p, float) * np.array([1.08, 0.93, 1.05])
    M, _, K = im.global_matrices(_with_p(default_model, p_true))
    data, _ = _data(M, K, default_model, seed=1, shapes=False)
    # wrong pair on purpose: a torsion-sensitive mode's frequency replaced by one 9 % off
    model_modes = solve_modes(assemble(default_model), 0.0, damped=False)
    tors = [m for m in model_modes.modes if m.character == "torsion" and m.frequency_hz > 100]
    target_f = tors[0].frequency_hz
    j = int(np.argmin([abs(m.frequency_hz - target_f) for m in data.modes]))
    bad = data.modes[j]
    data.modes[j] = MeasuredMode(label=bad.label, frequency_hz=bad.frequency_hz * 1.09,
                                 std_hz=bad.std_hz, speed_rpm=0.0, character=None)
    b = guarded_base_fit(default_model, data, 0.0, CachedAssembler())
    p_fit = b.robust_fit.values[:3]
    # the guarded fit recovers the true p despite the wrong pair ...
    assert np.max(np.abs(np.log(p_fit / p_true))) < 0.01, (p_fit, p_true)
    # ... and reports that mode as an outlier (or drops it at the gate)
    flagged = {o["measured"] for o in b.outliers} | {g["measured"] for g in b.gated}
    assert bad.label in flagged
    # the plain least-squares fit on the same pairs is moved by the wrong pair (the test
    # can fail: without the robust loss p would be off)
    ls = Problem(default_model, b.target, assembler=CachedAssembler()).fit()
    assert np.max(np.abs(np.log(ls.values[:3] / p_true))) > 3 * np.max(
        np.abs(np.log(p_fit / p_true)))


# ------------------------------------------------------------------ subspace pairing
def test_split_pair_is_paired_as_a_subspace(default_model):
    broken = default_model.copy()
    side = broken.end_bars.sides[1]
    side.scale = np.array(side.scale, float)
    side.scale[[10, 11]] = 0.0                       # two adjacent bars broken
    M, _, K = im.global_matrices(broken)
    data, f_true = _data(M, K, default_model, seed=2, noise=1e-5)
    modal = solve_modes(assemble(default_model), 0.0, damped=False)
    pairing = pair_modes(modal, data)
    split = []
    for g in pairing.groups:
        ps = [p for p in pairing.pairs if p.group == g]
        if len(ps) == 2 and abs(ps[0].f_measured / ps[1].f_measured - 1) > 2e-4:
            split.append(ps)
    assert split, "the broken bars split no repeated pair"
    for ps in split:
        # both members of the split measured pair go to the model's repeated pair
        assert {p.model_index for p in ps} == set(pairing.groups[ps[0].group])
        assert all(p.mac >= 0.5 for p in ps), ps
    # somewhere the single-mode MAC cannot pair them (the pair's basis is arbitrary) and
    # the 2-D subspace does
    assert any(p.mac_mode < 0.5 and p.mac >= 0.85 for ps in split for p in ps), split
    # for the fit, the group's members follow the measured frequency order
    srt = sorted_groups(pairing)
    for g in {p.group for ps in split for p in ps}:
        ps = sorted((p for p in srt.pairs if p.group == g), key=lambda p: p.f_measured)
        assert [p.f_model for p in ps] == sorted(p.f_model for p in ps)


# ------------------------------------------------------------------ forward selection
def test_two_effects_found_by_forward_selection(default_model):
    truth = default_model.copy()
    truth.disks.append(Disk(node=16, mass=6.0, polar_inertia=6.0 * 0.06 ** 2,
                            diametral_inertia=0.5 * 6.0 * 0.06 ** 2, name="hub"))
    b = truth.bearings[1]
    S = np.diag(np.sqrt([1, 1, 0.45, 1, 1, 1]))     # softened w direction at node 14
    b.K = S @ b.K @ S
    M, _, K = im.global_matrices(truth)
    data, _ = _data(M, K, default_model, seed=3)
    d = diagnose(default_model, data, effects=["added_mass", "bearing_orthotropy",
                                               "modulus_scale"], progress=False)
    rep = build_report(d)
    assert d.verdict == "effect found", d.noise["verdict_reasons"]
    names = {e["name"] for e in rep["effects"]}
    assert names == {"added_mass", "bearing_orthotropy"}, rep["effects"]
    am = next(e for e in rep["effects"] if e["name"] == "added_mass")
    assert am["choice"]["node"] == 16
    assert abs(am["parameters"]["mass"]["value"] - 6.0) < 3 * am["parameters"]["mass"]["std"] + 0.3
    assert rep["chosen_effect"] in names
    assert len(d.steps) == 2 and d.steps[1]["chi2"] < d.steps[0]["chi2"]
    # data from the coarse mesh: the mesh check must not move the diagnosis to a finer one
    assert d.mesh["diagnosed_on"] == "model as given"


# ------------------------------------------------------------------ localisation
def _pedestals(model, m_p=30.0, k_ratio=3.0):
    """M, K of the independent model with every bearing on a pedestal of mass m_p whose
    spring to ground is k_ratio times the bearing stiffness (v and w)."""
    M, _, K = im.global_matrices(model)
    n0 = M.shape[0]
    n = n0 + 2 * len(model.bearings)
    M2, K2 = np.zeros((n, n)), np.zeros((n, n))
    M2[:n0, :n0], K2[:n0, :n0] = M, K
    for j, b in enumerate(model.bearings):
        for d, q in ((1, n0 + 2 * j), (2, n0 + 2 * j + 1)):
            i = 6 * (b.node - 1) + d
            kb = b.K[d, d]
            K2[i, i] -= kb
            K2[np.ix_([i, q], [i, q])] += kb * np.array([[1.0, -1.0], [-1.0, 1.0]])
            K2[q, q] += k_ratio * kb
            M2[q, q] += m_p
    return M2, K2


def test_support_with_mass_is_localised(default_model):
    M, K = _pedestals(default_model)
    data, _ = _data(M, K, default_model, seed=4)
    d = diagnose(default_model, data, effects=["bearing_stiffness", "added_mass"], progress=False)
    rep = build_report(d)
    assert d.verdict == "unexplained residual"
    loc = rep["localisation"]
    assert loc["part"] == "bearings/supports" and loc["frequency_dependent"] is True
    assert set(loc["nodes"]) == {b.node for b in default_model.bearings}
    assert "behave dynamically" in loc["sentence"]


@pytest.mark.slow
def test_static_local_loss_is_not_called_frequency_dependent(default_model):
    # control for the test above: a 40 % softer lateral shaft element (a static change)
    e = 4
    M, _, K = im.global_matrices(default_model)
    K = im.soften_lateral(default_model, K, e, 0.4)
    data, _ = _data(M, K, default_model, seed=5)
    d = diagnose(default_model, data, effects=["bearing_stiffness", "added_mass"], progress=False)
    rep = build_report(d)
    assert d.verdict == "unexplained residual"
    loc = rep["localisation"]
    assert loc["frequency_dependent"] is False
    assert set(loc["nodes"]) & {e + 1, e + 2}, loc


def _flexible_rims(model, alpha=0.4, f_rim=1200.0):
    """M, K of the independent model with each end ring split into a hub (1 - alpha of
    its mass and inertia) and a rim (alpha) on springs tuned so that the rim alone
    vibrates at f_rim in every direction (a ring that is not rigid)."""
    M, _, K = im.global_matrices(model)
    n0 = M.shape[0]
    rings = [r.node for r in model.rings]
    n = n0 + 6 * len(rings)
    M2, K2 = np.zeros((n, n)), np.zeros((n, n))
    M2[:n0, :n0], K2[:n0, :n0] = M, K
    for j, nd in enumerate(rings):
        hub = np.arange(6 * (nd - 1), 6 * nd)
        rim = np.arange(n0 + 6 * j, n0 + 6 * j + 6)
        Mr = M[np.ix_(hub, hub)].copy()
        M2[np.ix_(hub, hub)] -= alpha * Mr
        M2[np.ix_(rim, rim)] += alpha * Mr
        k = alpha * np.diag(Mr) * (2 * np.pi * f_rim) ** 2
        for a, b, kk in zip(hub, rim, k):
            K2[np.ix_([a, b], [a, b])] += kk * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return M2, K2


@pytest.mark.slow
def test_flexible_end_rings_are_localised_at_the_rings(default_model):
    M, K = _flexible_rims(default_model)
    data, _ = _data(M, K, default_model, seed=6)
    d = diagnose(default_model, data, effects=["bearing_stiffness", "added_mass"], progress=False)
    rep = build_report(d)
    assert d.verdict == "unexplained residual"
    loc = rep["localisation"]
    assert loc["part"] == "rings" and loc["frequency_dependent"] is True, loc["sentence"]
    assert set(loc["nodes"]) <= {r.node for r in default_model.rings}
    assert "behave" in loc["sentence"]


# ------------------------------------------------------------------ no degrees of freedom
def test_no_dof_skips_the_search_and_says_why(default_model):
    from exudyn_rotor import default_model_path  # noqa: F401
    from exudyn_rotor.loop.measured import load_measured
    root = Path(__file__).resolve().parent.parent
    data = load_measured(root / "models" / "measured" / "paper_torsion",
                         n_nodes=default_model.n_nodes)
    d = diagnose(default_model, data, progress=False)
    assert d.candidates == []
    assert d.search_skipped and "no degrees of freedom" in d.search_skipped


# ------------------------------------------------------------------ noise without std_hz
def test_noise_estimated_without_std(default_model):
    p_true = np.asarray(default_model.p, float) * np.array([0.95, 1.04, 1.02])
    M, _, K = im.global_matrices(_with_p(default_model, p_true))
    data, _ = _data(M, K, default_model, seed=6, noise=3e-4)
    for i, m in enumerate(data.modes):
        data.modes[i] = MeasuredMode(label=m.label, frequency_hz=m.frequency_hz, std_hz=None,
                                     speed_rpm=0.0, character=None)
    d = diagnose(default_model, data, effects=["modulus_scale"], progress=False)
    est = d.noise["estimated"]
    assert "estimated" in d.noise["source"]
    assert 1.5e-4 < est["rel_std"] < 6e-4, est       # true 3e-4
    assert d.verdict == "no significant residual"


# ------------------------------------------------------------------ mesh error
def test_finer_physics_is_diagnosed_on_the_refined_mesh(default_model):
    from exudyn_rotor.loop.mesh import refine_model
    # the "measured" rotor: the independent model on a twice finer shaft mesh, p slightly off
    fine, nmap = refine_model(_with_p(default_model, np.asarray(default_model.p) * 1.03))
    M, _, K = im.global_matrices(fine)
    w2, X = sla.eigh(K, M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    rng = np.random.default_rng(8)
    sens = _sensors(default_model)                    # in the user's (coarse) numbering
    idx = sensor_indices([(nmap[n], d) for n, d in sens])
    keep = [k for k in range(len(f)) if 1.0 < f[k] <= 4000.0]
    modes = [MeasuredMode(label=str(j + 1), frequency_hz=float(f[k] * (1 + 3e-4 * rng.standard_normal())),
                          std_hz=float(3e-4 * f[k]), speed_rpm=0.0, character=None)
             for j, k in enumerate(keep)]
    shapes = np.column_stack([X[idx, k] + 0.02 * np.abs(X[idx, k]).max() * rng.standard_normal(len(idx))
                              for k in keep]).astype(complex)
    data = MeasuredData(source=Path("<fine mesh>"), modes=modes, sensors=sens, shapes=shapes)
    d = diagnose(default_model, data, effects=["modulus_scale"], progress=False)
    assert d.mesh["mesh_limited"] and d.mesh["diagnosed_on"] == "refined model", d.mesh
    assert d.verdict == "no significant residual", d.noise["verdict_reasons"]


def test_no_degrees_of_freedom_left_still_tests_the_largest_residual():
    """An effect with as many parameters as paired modes has no chi2 degrees of freedom; it
    used to pass both residual tests by default, so a fit that still missed a mode by 65 std
    (seed-47 pedestal case: 7 modes, 7 parameters of bearing_orthotropy + p) was 'effect
    found'. The largest residual is still tested (Sidak-corrected normal z)."""
    from scipy.stats import norm

    from exudyn_rotor.loop.selection import ALPHA_FIT, residual_tests
    bad = residual_tests(np.array([65.0, 0.3, -0.2, 0.1, 0.0, -1.0, 0.5]), 7)
    assert bad["p_chi2"] < ALPHA_FIT and bad["p_max"] < ALPHA_FIT
    exact = residual_tests(np.array([1e-6, -2e-6, 0.0]), 3)
    assert exact["p_chi2"] > 0.99 and exact["p_max"] > 0.99
    z = 2.5
    assert residual_tests(np.array([z, 0.0]), 2)["p_max"] == pytest.approx(1 - (1 - 2 * norm.sf(z)) ** 2)
