"""Levenberg-Marquardt updating, covariance and identifiability.

Reference values are the known parameters that generated the data: the "measured"
frequencies come from the core modal solver (``solve_modes`` of ``assemble``, damped
model) of a model with chosen p, independent of the cached assembler and the fit.
"""
import numpy as np
import pytest

from exudyn_rotor import assemble
from exudyn_rotor.analysis.modal import solve_modes
from exudyn_rotor.loop.effects import BaseTuning, get_effect
from exudyn_rotor.loop.sensitivity import CachedAssembler, solve
from exudyn_rotor.loop.updating import Problem, Target, identifiability


def _target(default_model, truth_model, n=24, noise=0.0, seed=0, modes=None):
    """Target: the first n elastic modes of truth_model, paired by construction."""
    r = solve_modes(assemble(truth_model), 0.0)
    el = [m for m in r.modes if m.frequency_hz > 1.0][:n]
    if modes is not None:
        el = [el[i] for i in modes]
    f = np.array([m.frequency_hz for m in el])
    rng = np.random.default_rng(seed)
    fm = f * (1 + noise * rng.standard_normal(len(f)))
    # reference shapes for pairing: the truth's own undamped modes (a pairing oracle)
    M, G, K = CachedAssembler().matrices(truth_model)
    st = solve(M, G, K)
    idx = [m.index - 1 for m in el]
    sig = np.maximum(noise, 1e-4) * fm
    return Target(fm, sig, [str(i) for i in range(len(fm))], 0.0, st.shapes[:, idx], st.freq_hz[idx])


def test_lm_recovers_p_from_noise_free_data(default_model):
    p_true = {"p1": 1.25, "p2": 0.85, "p3": 1.08}
    truth = BaseTuning().apply(default_model, p_true)
    tg = _target(default_model, truth)
    fit = Problem(default_model, tg).fit()
    assert fit.converged
    for name, v, sd in zip(fit.names, fit.values, fit.std):
        assert v == pytest.approx(p_true[name], rel=2e-2)
        assert abs(v - p_true[name]) < 3 * sd
    assert np.sqrt(np.mean(((fit.f_model - tg.f_meas) / tg.f_meas) ** 2)) < 1e-4


def test_effect_and_p_fitted_together_with_coverage(default_model):
    """Noisy data (0.1 %): the fitted parameters lie within 3 std of the truth, and the
    normalised errors (fit - truth)/std over seeds and parameters scatter like N(0, 1)."""
    eff = get_effect("bearing_stiffness")
    names = [p.name for p in eff.params(default_model)]
    truth_vals = {names[0]: 1.0, names[1]: 1.6}
    p_true = {"p1": 0.9, "p2": 1.1, "p3": 0.95}
    truth = eff.apply(BaseTuning().apply(default_model, p_true), truth_vals)
    zs = []
    for seed in range(4):
        tg = _target(default_model, truth, noise=1e-3, seed=seed)
        fit = Problem(default_model, tg, eff).fit()
        ref = {**p_true, **truth_vals}
        for name, v, s in zip(fit.names, fit.values, fit.std):
            zs.append((v - ref[name]) / s)
    zs = np.array(zs)
    assert np.all(np.abs(zs) < 3.5)
    assert 0.3 < np.sqrt(np.mean(zs ** 2)) < 2.0


def test_identifiability_flags_parameters_the_data_cannot_see(default_model):
    """Torsion modes do not depend on the radial bearing stiffness: fitting bearing scales
    to torsion modes only must flag them unidentifiable, while p1, p2 stay identified."""
    truth = BaseTuning().apply(default_model, {"p1": 1.2, "p2": 0.9})
    r = solve_modes(assemble(truth), 0.0)
    el = [m for m in r.modes if m.frequency_hz > 1.0][:40]
    tors = [i for i, m in enumerate(el) if m.character == "torsion"][:5]
    assert len(tors) >= 4
    tg = _target(default_model, truth, n=40, modes=tors)
    fit = Problem(default_model, tg, get_effect("bearing_stiffness")).fit()
    d = fit.parameters_dict()
    bear = [k for k in d if k.endswith("_scale")]
    assert bear and not any(d[k]["identified"] for k in bear)
    assert d["p1"]["identified"] or d["p2"]["identified"]


def test_identifiability_flags_collinear_pair():
    """Two identical sensitivity columns: |correlation| ~ 1, both not identified."""
    rng = np.random.default_rng(1)
    a = rng.standard_normal(20) * 50
    b = rng.standard_normal(20) * 50
    J = np.column_stack([a, a * 1.0000001, b])
    prior = np.ones(3)
    F = J.T @ J + np.eye(3)
    cov = np.linalg.inv(F)
    ident, notes, sv, corr = identifiability(J, prior, cov, ["x", "y", "z"])
    assert ident == [False, False, True]
    assert "collinear" in notes[0] or "unidentifiable" in notes[0]
