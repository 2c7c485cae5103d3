"""The real-arithmetic gyroscopic solve of ``loop.sensitivity.solve`` against an independent
reference: the same modal-reduced problem (lowest N_REDUCED standstill modes) written as a
first-order state-space matrix and solved by the general non-symmetric ``scipy.linalg.eig``
(no Hermitian structure, no clustering). Frequencies to 1e-9 relative, shapes MAC 0.9999,
at standstill and at speed, also where the real path must resolve near-repeated pairs.
"""
import numpy as np
import pytest
import scipy.linalg as sla

from exudyn_rotor.loop import sensitivity
from exudyn_rotor.loop.sensitivity import N_REDUCED, CachedAssembler, gyroscopic_eigen, solve
from exudyn_rotor.units import RPM


def reference(M, G, K, speed_rpm, nr=N_REDUCED):
    """(frequencies [Hz] ascending, shapes) of the reduced undamped gyroscopic problem."""
    lam, P = sla.eigh(K, M)
    if speed_rpm == 0.0:
        return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi), P
    lam, P = lam[:nr], P[:, :nr]
    el = lam > 1e-8 * lam[-1]
    Pe, le = P[:, el], lam[el]
    ne = len(le)
    # a'' + Omega Gr a' + Lambda a = 0 -> z' = A z, z = [a', a]
    A = np.block([[-speed_rpm * RPM * (Pe.T @ G @ Pe), -np.diag(le)],
                  [np.eye(ne), np.zeros((ne, ne))]])
    s, Z = sla.eig(A)
    keep = np.nonzero(s.imag > 0)[0]
    keep = keep[np.argsort(s.imag[keep])]
    X = Pe @ Z[ne:, keep]
    f = np.r_[np.zeros(nr - ne), s.imag[keep] / (2 * np.pi)]
    return f, np.column_stack([P[:, ~el], X])


def mac(a, b):
    return np.abs(np.einsum("ij,ij->j", a.conj(), b)) ** 2 / (
        np.einsum("ij,ij->j", a.conj(), a).real * np.einsum("ij,ij->j", b.conj(), b).real)


def check(st, f_ref, X_ref, n_check=60):
    f = st.freq_hz
    el = np.nonzero(f_ref > 1.0)[0][:n_check]
    assert len(f) == len(f_ref)
    assert np.max(np.abs(f[el] / f_ref[el] - 1.0)) < 1e-9
    assert np.min(mac(st.shapes[:, el], X_ref[:, el])) > 0.9999
    # the imaginary part of the eigenvalue (damping) is 0: undamped problem
    assert np.all(np.isfinite(f))


@pytest.mark.parametrize("speed", [0.0, 1e-3, 1.0, 3000.0, 12000.0])
def test_fast_solve_equals_reference(default_model, speed):
    M, G, K = CachedAssembler().matrices(default_model)
    check(solve(M, G, K, speed), *reference(M, G, K, speed))


def test_fast_solve_isotropic_repeated_pairs(default_model, monkeypatch):
    """Exactly repeated standstill pairs (G = 0 at a spin speed: every mu^2 four-fold in the
    real path, clusters larger than 2) and a gyroscopic matrix on them."""
    M, G, K = CachedAssembler().matrices(default_model)
    Z = np.zeros_like(G)
    check(solve(M, Z, K, 3000.0), *reference(M, Z, K, 3000.0))
    # the complex Hermitian path (taken when the real path's checks fail) agrees too
    monkeypatch.setattr(sensitivity, "INVARIANCE_REL", -1.0)
    check(solve(M, G, K, 3000.0), *reference(M, G, K, 3000.0))


def real_path_taken(lam, A):
    return sensitivity._gyroscopic_real(lam, np.sqrt(lam), A, np.eye(len(lam))) is not None


def test_real_path_is_taken_on_the_default_rotor(default_model):
    M, G, K = CachedAssembler().matrices(default_model)
    lam, P = sla.eigh(K, M)
    el = np.nonzero(lam[:N_REDUCED] > 1e-8 * lam[N_REDUCED - 1])[0]
    Gr = P[:, el].T @ G @ P[:, el]
    for speed in (1e-3, 1.0, 3000.0, 12000.0, 1e5):
        assert real_path_taken(lam[el], speed * RPM * Gr)


def test_real_and_complex_paths_agree_on_random_gyroscopic_problems():
    rng = np.random.default_rng(5)
    for n in (3, 10, 40):
        lam = np.sort(rng.uniform(1.0, 1e4, n))
        lam[1] = lam[0] * (1 + 1e-9)          # a near-repeated pair
        B = rng.normal(size=(n, n))
        A = 3.0 * (B - B.T)
        assert real_path_taken(lam, A)
        m1, v1 = gyroscopic_eigen(lam, A, real=True)
        m2, v2 = gyroscopic_eigen(lam, A, real=False)
        assert np.max(np.abs(m1 / m2 - 1)) < 1e-11
        assert np.min(mac(v1, v2)) > 1 - 1e-9


def test_solve_cache_returns_equal_matrices_only(default_model, monkeypatch):
    """A repeated solve at identical matrices returns the cached state; any changed entry,
    another speed, or a caller changing its arrays afterwards does not reuse it wrongly."""
    monkeypatch.setattr(sensitivity, "SOLVE_CACHE", 8)
    sensitivity.clear_cache()
    M, G, K = CachedAssembler().matrices(default_model)
    a = solve(M, G, K, 3000.0)
    assert solve(M.copy(), G.copy(), K.copy(), 3000.0) is a
    assert solve(M, G, K, 3001.0) is not a
    K2 = K.copy()
    K2[10, 10] *= 1 + 1e-15
    b = solve(M, G, K2, 3000.0)
    assert b is not a
    ref = reference(M, G, K2, 3000.0)
    check(b, *ref)
    K[10, 10] *= 1.01                      # the caller changes its array in place
    c = solve(M, G, K, 3000.0)
    assert c is not a and c.freq_hz[10] != a.freq_hz[10]
    assert not np.array_equal(a.K, K)      # the cached state kept its own copy
    sensitivity.clear_cache()
