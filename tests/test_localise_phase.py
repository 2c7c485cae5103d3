"""The localisation at a test speed does not depend on the arbitrary phase of the complex
whirl shapes (an eigen-solver may return any e^(i alpha) x): it uses x^H A x / x^H M x.
Before, the real part of the shape was used, i.e. an arbitrary direction of the orbit."""
from types import SimpleNamespace

import numpy as np
import pytest

from exudyn_rotor.loop.diagnosis import localise
from exudyn_rotor.loop.sensitivity import CachedAssembler, ModalState, solve
from exudyn_rotor.loop.updating import Target


def _case(model, phase):
    M, G, K = CachedAssembler().matrices(model)
    st = solve(M, G, K, 3000.0)
    idx = np.arange(2, 26)
    X = st.shapes * phase[None, :]
    st2 = ModalState(st.freq_hz, X, st.lam, st.M, st.G, st.K, st.speed_rpm)
    f = st.freq_hz[idx]
    # a residual with structure: a stiffer drive-end support seen by every mode
    rng = np.random.default_rng(3)
    f_meas = f * (1 + 0.004 * np.abs(X[12, idx]) / np.abs(X[12, idx]).max()
                  + 2e-4 * rng.standard_normal(len(idx)))
    tg = Target(f_meas, 1e-3 * f_meas, [f"m{i}" for i in idx], 3000.0, X[:, idx], f)
    bf = SimpleNamespace(state=st2, indices=idx, f_model=f, model=model)
    return localise(bf, tg)


def test_localisation_at_speed_is_phase_invariant(default_model):
    n = 72
    a = _case(default_model, np.ones(n))
    rng = np.random.default_rng(11)
    b = _case(default_model, np.exp(1j * rng.uniform(0, 2 * np.pi, n)))
    assert a["nodes"] == b["nodes"] and a["part"] == b["part"] and a["kind"] == b["kind"]
    for k in ("supports", "rings"):
        assert len(a[k]) == len(b[k])
    sa = a["node_scores"]
    sb = b["node_scores"]
    assert list(sa) == list(sb)
    assert np.allclose(list(sa.values()), list(sb.values()), rtol=1e-9, atol=1e-12)


def test_localisation_ignores_parameters_that_move_no_mode(default_model, monkeypatch):
    """A tuning parameter with a round-off sensitivity column must not project out a
    random direction of the residual (its QR direction is arbitrary)."""
    import exudyn_rotor.loop.updating as U
    orig = U.Problem.jacobian
    out = []
    for seed in (1, 2):
        rng = np.random.default_rng(seed)

        def jac(self, *a, **k):
            J = orig(self, *a, **k)
            J[:, 0] = 1e-22 * rng.standard_normal(J.shape[0])   # p1 moves nothing
            return J
        monkeypatch.setattr(U.Problem, "jacobian", jac)
        out.append(_case(default_model, np.ones(72)))
    a, b = out
    assert a["residual_share_beyond_p"] == pytest.approx(b["residual_share_beyond_p"], rel=1e-9)
    assert a["nodes"] == b["nodes"] and a["part"] == b["part"]
