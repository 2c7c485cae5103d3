"""Fast re-assembly, eigen-solution and analytic eigenvalue sensitivities (issue 5, step 3).

* :class:`CachedAssembler` gives the undamped M, G (unit spin), K of a model. It takes
  every part from the assembly stream (:mod:`exudyn_rotor.assembly.stream`), as
  :func:`exudyn_rotor.assembly.system.assemble` does, but caches what does not change
  between the many models of a fit: the shaft matrices (keyed by the shaft's data) and,
  per cage side, the stream's unit matrices of each bar's six stiffness components
  (eq. 12 is linear in the six stiffnesses), so a change of p3 or of a bar's scale is a
  weighted sum instead of 124 new 12x12 blocks.
* :func:`solve` returns the modes: at standstill the real, mass-normalised modes of
  K x = lambda M x (``scipy.linalg.eigh``); at a spin speed the undamped gyroscopic
  problem (s^2 M + s Omega G + K) x = 0, s = i omega, reduced to the lowest
  ``N_REDUCED`` standstill modes (error < 1e-6 relative on the modes the loop uses, see
  tests/test_sensitivity.py). The reduced problem is solved in real arithmetic
  (:func:`gyroscopic_eigen`: one real symmetric eigh of -Hs^2 instead of a complex Hermitian
  one of the same size: the whole at-speed solve 1.5x faster, frequencies equal to ~1e-14;
  tests/test_sensitivity_fast.py), and
  the last ``SOLVE_CACHE`` solves are reused for identical matrices.
* :func:`frequency_derivatives` gives d f / d theta for each requested mode from
  derivative matrices dM, dK (and a speed derivative). The eigen-derivative is analytic:

  - standstill, distinct mode: d lambda = phi^T (dK - lambda dM) phi (phi mass-normalised),
    d f = d lambda / (8 pi^2 f);
  - standstill, repeated cluster (relative gap < ``repeated_tol``): the derivatives
    are the eigenvalues of the projected matrix Phi_c^T (dK - lambda_c dM) Phi_c, assigned
    in ascending order (an arbitrary basis of a repeated pair has no individual
    derivative, the subspace does); when that matrix is diagonal (the perturbation does
    not couple the members, e.g. a torsion and a bending mode that cross) its diagonal; for the spin speed the projected matrix is
    (i / 2) Phi_c^T G Phi_c (gyroscopic splitting +- g Omega / 2);
  - at speed: ds = -x^H (s^2 dM + s (dOmega G) + dK) x / x^H (2 s M + Omega G) x, the
    left eigenvector of the undamped gyroscopic problem being x itself; d omega = Im ds.

The derivative *matrices* dM, dK with respect to a model parameter may be taken by
finite difference of the assembled matrices (they are exact for the parameters that
enter linearly); only the eigen-derivative has to be analytic.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..assembly.contribution import pair_dofs
from ..assembly.end_bars import p3_scaled
from ..assembly.scatter import scatter_add
from ..assembly.stream import contributions
from ..model.schema import RotorModel
from ..units import HZ as TWO_PI
from ..units import RPM

#: the parts rebuilt on every call (cheap: a few 6x6 and 12x12 blocks)
UNCACHED_PARTS = ("disks", "armature", "rings", "bearings", "armature_coupling")


class CachedAssembler:
    """Undamped M, G (unit spin), K of a model, equal to :func:`assemble`'s, with caches.

    Parts are rebuilt from the model every call except the two expensive ones, whose
    inputs are used as cache keys: the shaft (node_x, diameters, material, shear) and
    each cage side's per-bar unit stiffness matrices (geometry only).
    """

    def __init__(self, max_entries: int = 64):
        self._shaft: dict = {}
        self._bars: dict = {}
        self._ixs: dict = {}
        self.max_entries = max_entries

    # ---- parts ------------------------------------------------------------
    def _shaft_mats(self, model: RotorModel, n: int):
        sh = model.shaft
        m = sh.material
        # K is linear in (E, G) at a fixed ratio E/G (Phi depends on E/G only), M and G
        # do not depend on them: the cache key holds E/G, and K is scaled by E / E_cached
        key = (n, sh.node_x.tobytes(), np.asarray(sh.outer_d, float).tobytes(),
               np.asarray(sh.inner_d, float).tobytes(), round(m.E / m.G, 12), m.rho,
               bool(sh.shear), sh.shear_coefficient, _layers_key(sh))
        hit = self._shaft.get(key)
        if hit is not None:
            M, G, K, E0 = hit
            return M, G, (K if m.E == E0 or sh.layers else K * (m.E / E0))
        mats = scatter_add(contributions(model, ["shaft"]),
                           {k: np.zeros((n, n)) for k in ("M", "G", "K")})
        M, G, K = mats["M"], mats["G"], mats["K"]
        if len(self._shaft) >= self.max_entries:
            self._shaft.clear()
        self._shaft[key] = (M, G, K, m.E)
        return M, G, K

    def _bar_units(self, model: RotorModel, side) -> np.ndarray:
        """(count, 6*144): bar i's 12x12 matrix for a unit value of stiffness n (from the stream)."""
        eb = model.end_bars
        X = model.node_x()
        xp, xr = X[side.packet_node - 1], X[side.ring_node - 1]
        key = (eb.count, eb.angle_offset, eb.radius_packet, eb.radius_ring, eb.coupling_point,
               side.x_packet, side.x_ring, side.packet_node, side.ring_node, xp, xr)
        hit = self._bars.get(key)
        if hit is not None:
            return hit
        nodes = (side.packet_node, side.ring_node)
        U = np.array([c.units for c in contributions(model, ["bars"], units=True)
                      if c.nodes == nodes]).reshape(eb.count, 6 * 144)
        if len(self._bars) >= self.max_entries:
            self._bars.clear()
        self._bars[key] = U
        return U

    def _ix(self, a: int, b: int):
        key = (a, b)
        ix = self._ixs.get(key)
        if ix is None:
            idx = pair_dofs(a, b)
            ix = self._ixs[key] = np.ix_(idx, idx)
        return ix

    # ---- global -------------------------------------------------------------
    def matrices(self, model: RotorModel):
        """(M, G, K) of ``model`` [kg, kg m^2 ..; unit spin; N/m, N m/rad], symmetric M, K."""
        model.refuse_cross_coupled("the close loop (undamped symmetric eigen-solves)")
        n = model.n_dof
        Ms, Gs, Ks = self._shaft_mats(model, n)
        M = Ms.copy(); G = Gs.copy(); K = Ks.copy()
        scatter_add(contributions(model, UNCACHED_PARTS), {"M": M, "G": G, "K": K})
        if model.end_bars is not None:
            for s in model.end_bars.sides:
                U = self._bar_units(model, s)
                k = p3_scaled(s.stiffness, model.p[2])
                Kloc = (k @ (np.asarray(s.scale, float) @ U).reshape(6, 144)).reshape(12, 12)
                K[self._ix(s.packet_node, s.ring_node)] += Kloc
        return 0.5 * (M + M.T), G, 0.5 * (K + K.T)


@dataclass
class ModalState:
    """All modes of one model at one speed.

    freq_hz (n,), ascending; shapes (n_dof, n) — real and mass-normalised at standstill,
    complex with x^H (2 s M + Omega G) x = 2 i omega... (see :func:`solve`) at speed;
    lam: omega^2 [rad^2/s^2]; M, G, K the matrices; speed_rpm the spin speed.
    """

    freq_hz: np.ndarray
    shapes: np.ndarray
    lam: np.ndarray
    M: np.ndarray
    G: np.ndarray
    K: np.ndarray
    speed_rpm: float
    _den: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def at_speed(self) -> bool:
        return self.speed_rpm != 0.0

    def speed_terms(self, idx: np.ndarray):
        """(x^H (2 s M + Omega G) x, x^H G x) of the modes ``idx`` at speed, s = i omega
        (the parameter-free parts of the eigenvalue derivative; cached per mode)."""
        miss = [int(k) for k in idx if int(k) not in self._den]
        if miss:
            X = self.shapes[:, miss]
            s = 1j * TWO_PI * self.freq_hz[miss]
            xm = np.einsum("ij,ij->j", X.conj(), self.M @ X)
            xg = np.einsum("ij,ij->j", X.conj(), self.G @ X)
            den = 2.0 * s * xm + self.speed_rpm * RPM * xg
            self._den.update(zip(miss, zip(den.tolist(), xg.tolist())))
        out = np.array([self._den[int(k)] for k in idx], complex).reshape(-1, 2)
        return out[:, 0], out[:, 1]


#: standstill modes kept for the gyroscopic problem at speed (modal reduction)
N_REDUCED = 72


#: solves kept for repeated evaluations at identical matrices (0: no cache)
SOLVE_CACHE = 64
#: the gyroscopic problem in real arithmetic (False: the complex Hermitian eigh; benchmarks)
REAL_GYRO = True
_cache: OrderedDict = OrderedDict()
_weights: dict = {}


def _fingerprint(A: np.ndarray) -> float:
    """A random linear functional of A's entries (a cache key; hits are verified exactly)."""
    w = _weights.get(A.size)
    if w is None:
        w = _weights[A.size] = np.random.default_rng(A.size).uniform(0.5, 1.5, A.size)
    return float(np.dot(A.ravel(), w))


def clear_cache() -> None:
    """Forget the cached solves (benchmarks time runs from a cold cache)."""
    _cache.clear()


def solve(M: np.ndarray, G: np.ndarray, K: np.ndarray, speed_rpm: float = 0.0,
          n_reduced: int | None = N_REDUCED) -> ModalState:
    """Modes (ascending frequency) of the undamped rotor at ``speed_rpm`` [rpm].

    At standstill all modes. At speed the gyroscopic problem is solved in the basis of the
    lowest ``n_reduced`` standstill modes (None: all, i.e. exact); the returned number of
    modes is then ``n_reduced``. The last ``SOLVE_CACHE`` solves are kept: the same
    matrices (compared entry by entry) at the same speed return the same state (treat it
    as read-only).
    """
    if not SOLVE_CACHE:
        return _solve(M, G, K, speed_rpm, n_reduced)
    key = (float(speed_rpm), n_reduced, M.shape, _fingerprint(M), _fingerprint(K), _fingerprint(G))
    hit = _cache.get(key)
    if hit is not None and all(np.array_equal(a, b) for a, b in zip(hit[0], (M, G, K))):
        _cache.move_to_end(key)
        return hit[1]
    st = _solve(M, G, K, speed_rpm, n_reduced)
    # the cached state holds its own copies (a caller may change its arrays in place later)
    st.M, st.G, st.K = own = (M.copy(), G.copy(), K.copy())
    _cache[key] = (own, st)
    while len(_cache) > SOLVE_CACHE:
        _cache.popitem(last=False)
    return st


def _solve(M, G, K, speed_rpm, n_reduced) -> ModalState:
    if speed_rpm == 0.0:
        lam, X = sla.eigh(K, M, check_finite=False)
        f = np.sign(lam) * np.sqrt(np.abs(lam)) / TWO_PI
        return ModalState(f, X, lam, M, G, K, 0.0)
    om = speed_rpm * RPM
    n = M.shape[0]
    nr = n if n_reduced is None else min(int(n_reduced), n)
    # modal reduction on the standstill modes (exact when nr = n): a = Phi^T M x,
    # (s^2 I + s Omega Phi^T G Phi + Lambda) a = 0
    lam0, P = sla.eigh(K, M, check_finite=False)
    lam0, P = lam0[:nr], P[:, :nr]
    # rigid-body modes (lambda ~ 0) have no gyroscopic coupling worth keeping: they stay
    # at 0 Hz; the elastic ones form the Hermitian problem below
    el = lam0 > 1e-8 * max(lam0[-1], 1.0)
    Pe, le = P[:, el], lam0[el]
    Gr = Pe.T @ G @ Pe
    # first order form A1 z' + A0 z = 0, z = [a', a], A1 = diag(I, Lambda),
    # A0 = [[Omega Gr, Lambda], [-Lambda, 0]] (skew): with v = A1^(1/2) z the matrix
    # H = i A1^(-1/2) A0 A1^(-1/2) is Hermitian and its positive eigenvalues are omega
    ne = len(le)
    # x = Pe a, a = Lambda^(-1/2) v_2: the basis B = Pe Lambda^(-1/2) maps v_2 to x
    mu, Xe = gyroscopic_eigen(le, om * Gr, Pe / np.sqrt(le)[None, :], real=REAL_GYRO)
    w = np.r_[np.zeros(nr - ne), mu]
    X = np.column_stack([P[:, ~el], Xe]) if nr > ne else Xe
    X = X / np.linalg.norm(X, axis=0)
    return ModalState(w / TWO_PI, X, w ** 2, M, G, K, float(speed_rpm))


#: consecutive eigenvalues of -Hs^2 closer than this (relative) form one cluster whose
#: invariant subspace is resolved by the Hermitian matrix itself (a near-repeated pair)
CLUSTER_REL = 1e-3
#: the real path is used only when the coupling it neglects between clusters bounds the
#: frequency error below this (relative) and the shape error below 1e-6 rad; else the
#: complex Hermitian solve
INVARIANCE_REL = 1e-12


def gyroscopic_eigen(lam: np.ndarray, A: np.ndarray, B: np.ndarray | None = None,
                     real: bool = True):
    """Positive eigenvalues mu (ascending, rad/s) of H = i Hs, Hs = [[A, S], [-S, 0]],
    S = diag(sqrt(lam)), A real skew (Omega times the reduced G), and B v_2 for the lower
    halves v_2 of their unit eigenvectors (columns; B = None: v_2 itself).

    ``real=True`` works in real arithmetic: -Hs^2 = Hs^T Hs is real symmetric with every
    mu^2 twice; its eigenvectors, grouped into clusters of (near-)equal eigenvalues, span
    invariant subspaces of Hs, on which the small Hermitian problems give mu and v (a
    2-cluster in closed form). The coupling that Hs leaves between the computed clusters is
    measured; when it could move a frequency by more than ``INVARIANCE_REL`` the complex
    Hermitian eigh of the whole 2n x 2n matrix is used (``real=False``: always).
    """
    ne = len(lam)
    sq = np.sqrt(lam)
    B = np.eye(ne) if B is None else B
    if real and ne:
        out = _gyroscopic_real(lam, sq, A, B)
        if out is not None:
            return out
    Hs = np.zeros((2 * ne, 2 * ne))
    Hs[:ne, :ne] = A
    Hs[:ne, ne:] = np.diag(sq)
    Hs[ne:, :ne] = -np.diag(sq)
    mu, V = np.linalg.eigh(1j * Hs)
    posi = np.nonzero(mu > 0)[0]
    posi = posi[np.argsort(mu[posi])][:ne]
    V2 = V[ne:, posi]
    return mu[posi], B @ V2.real + 1j * (B @ V2.imag)


def _gyroscopic_real(lam, sq, A, B):
    """The real path of :func:`gyroscopic_eigen`, or None when its checks fail."""
    ne = len(lam)
    N = np.empty((2 * ne, 2 * ne))          # -Hs^2 = [[S^2 - A^2, -A S], [S A, S^2]]
    N[:ne, :ne] = -(A @ A)
    N[:ne, :ne].flat[::ne + 1] += lam
    N[:ne, ne:] = -A * sq[None, :]
    N[ne:, :ne] = sq[:, None] * A
    N[ne:, ne:] = np.diag(lam)
    w2, U = np.linalg.eigh(N)
    if w2[0] <= 0.0:
        return None
    gap = np.diff(w2) > CLUSTER_REL * w2[1:]
    starts = np.r_[0, np.nonzero(gap)[0] + 1]
    sizes = np.diff(np.r_[starts, 2 * ne])
    if np.any(sizes % 2):
        return None
    U1, U2 = U[:ne], U[ne:]
    HU = np.vstack([A @ U1 + sq[:, None] * U2, -sq[:, None] * U1])   # Hs U
    # the blocks T_c = U_c^T Hs U_c and the residual R = Hs U - U_c T_c (U orthonormal:
    # |R| = the coupling Hs leaves between clusters)
    two = sizes == 2
    i0 = starts[two]
    ua, ub, ha, hb = U[:, i0], U[:, i0 + 1], HU[:, i0], HU[:, i0 + 1]
    taa, tab = np.einsum("ij,ij->j", ua, ha), np.einsum("ij,ij->j", ua, hb)
    tba, tbb = np.einsum("ij,ij->j", ub, ha), np.einsum("ij,ij->j", ub, hb)
    e2 = np.sum((ha - ua * taa - ub * tba) ** 2) + np.sum((hb - ua * tab - ub * tbb) ** 2)
    blocks = {}
    for st, sz in zip(starts[~two], sizes[~two]):
        Tc = U[:, st:st + sz].T @ HU[:, st:st + sz]
        e2 += np.sum((HU[:, st:st + sz] - U[:, st:st + sz] @ Tc) ** 2)
        blocks[st] = Tc
    e = float(np.sqrt(e2))
    c = tab
    # the neglected coupling E moves an eigenvalue by <= |E|^2 / delta and turns its
    # eigenvector by <= |E| / delta (delta: distance to the other clusters' eigenvalues,
    # the nearest being a neighbour in the sorted list or a negative one at <= -lo)
    r = np.sqrt(w2)
    lo, hi = r[starts], r[starts + sizes - 1]
    sep = lo[1:] - hi[:-1]
    delta = np.minimum(np.r_[np.inf, sep], np.r_[sep, np.inf])
    delta = np.minimum(delta, lo + lo[0])
    if np.any(delta <= 0) or np.any(e * e > INVARIANCE_REL * lo * delta) or np.any(e > 1e-6 * delta):
        return None
    W = B @ U2 / np.sqrt(2.0)               # B v_2 of the real basis vectors (scaled)
    mu = np.empty(ne)
    X = np.empty((B.shape[0], ne), complex)
    # [[0, c], [-c, 0]]: i Hc (1, b) = mu (1, b) with b = -i sign(c), mu = |c|
    cols = np.cumsum(sizes // 2) - sizes // 2        # first output column of each cluster
    k = cols[two]
    mu[k] = np.abs(c)
    X.real[:, k] = W[:, i0]
    X.imag[:, k] = -np.sign(c)[None, :] * W[:, i0 + 1]
    for st, sz, col in zip(starts[~two], sizes[~two], cols[~two]):
        m, Y = np.linalg.eigh(1j * blocks[st])
        pos = np.nonzero(m > 0)[0]
        if len(pos) != sz // 2:
            return None
        mu[col:col + sz // 2] = m[pos]
        X[:, col:col + sz // 2] = np.sqrt(2.0) * (W[:, st:st + sz] @ Y[:, pos])
    order = np.argsort(mu, kind="stable")
    return mu[order], X[:, order]


def clusters(freq_hz: np.ndarray, idx, repeated_tol: float) -> list[list[int]]:
    """Group the (sorted) mode indices ``idx`` into runs with relative gap < repeated_tol.

    Only the requested modes and their immediate neighbours in the full spectrum count:
    a cluster is completed with unrequested neighbours so the subspace is whole.
    """
    f = np.asarray(freq_hz)
    n = len(f)
    seen, out = set(), []
    for i in sorted(set(int(k) for k in idx)):
        if i in seen:
            continue
        lo = i
        while lo > 0 and abs(f[lo] - f[lo - 1]) < repeated_tol * max(abs(f[lo]), 1e-12):
            lo -= 1
        hi = i
        while hi < n - 1 and abs(f[hi + 1] - f[hi]) < repeated_tol * max(abs(f[hi]), 1e-12):
            hi += 1
        grp = list(range(lo, hi + 1))
        seen.update(grp)
        out.append(grp)
    return out


def eigenvalue_derivatives(state: ModalState, idx, dM: np.ndarray | None, dK: np.ndarray | None,
                           dspeed_rpm: float = 0.0, repeated_tol: float = 1e-6) -> np.ndarray:
    """d f_i [Hz per unit parameter] for the 0-based mode indices ``idx``.

    dM, dK: derivative matrices of M and K with respect to the parameter (None = zero);
    dspeed_rpm: derivative of the spin speed [rpm per unit parameter]. Analytic formulas,
    see the module docstring. At standstill near-repeated clusters use the subspace.
    """
    idx = [int(i) for i in idx]
    n = state.M.shape[0]
    dM = np.zeros((n, n)) if dM is None else dM
    dK = np.zeros((n, n)) if dK is None else dK
    # the derivative matrices of a parameter are local: work on their non-zero rows/cols
    nz = np.nonzero(np.any(dK != 0, axis=1) | np.any(dM != 0, axis=1))[0]
    dKr, dMr = dK[np.ix_(nz, nz)], dM[np.ix_(nz, nz)]
    out = {}
    if not state.at_speed:
        X = state.shapes
        groups = clusters(state.freq_hz, idx, repeated_tol)
        singles = [g[0] for g in groups if len(g) == 1]
        if singles:
            Pr = X[np.ix_(nz, singles)]
            dl = np.einsum("ij,ij->j", Pr, dKr @ Pr) - state.lam[singles] * np.einsum(
                "ij,ij->j", Pr, dMr @ Pr)
            f = state.freq_hz[singles]
            val = np.where(f > 0, dl / (2.0 * TWO_PI * np.maximum(f, 1e-300)) / TWO_PI, 0.0)
            out.update(zip(singles, val.tolist()))
        for grp in groups:
            if len(grp) == 1:
                continue
            lam_c = state.lam[grp]
            Phi = X[:, grp]
            Pr = Phi[nz, :]
            if len(grp) == 1:
                ph = Pr[:, 0]
                dlam = np.array([ph @ (dKr @ ph) - lam_c[0] * (ph @ (dMr @ ph))])
                dom = np.zeros(1)
            else:
                lm = float(np.mean(lam_c))
                P = Pr.T @ (dKr - lm * dMr) @ Pr
                P = 0.5 * (P + P.T)
                off = P - np.diag(np.diag(P))
                spread = np.ptp(np.diag(P)) if len(grp) > 1 else 0.0
                if np.max(np.abs(off), initial=0.0) < 1e-3 * max(spread, 1e-300):
                    dlam = np.diag(P).copy()   # decoupled (e.g. modes of different families)
                else:
                    dlam = np.linalg.eigvalsh(P)
                # gyroscopic first-order splitting: eigenvalues of (i/2) Phi^T G Phi
                if dspeed_rpm:
                    H = 0.5j * (Phi.T @ state.G @ Phi)
                    dom = np.linalg.eigvalsh(0.5 * (H + H.conj().T)) * dspeed_rpm * RPM
                else:
                    dom = np.zeros(len(grp))
            for j, k in enumerate(grp):
                f = state.freq_hz[k]
                if f <= 0:
                    out[k] = 0.0
                    continue
                om = TWO_PI * f
                # d omega from stiffness/mass: d lambda / (2 omega); speed term separately
                out[k] = float((dlam[j] / (2.0 * om) + dom[j]) / TWO_PI)
        return np.array([out[i] for i in idx])
    dOm = dspeed_rpm * RPM
    idx = np.asarray(idx, int)
    w = TWO_PI * state.freq_hz[idx]
    ok = w > 0
    res = np.zeros(len(idx))
    if ok.any():
        ki = idx[ok]
        s = 1j * w[ok]
        den, xg = state.speed_terms(ki)
        Xr = state.shapes[np.ix_(nz, ki)]
        xdm = np.einsum("ij,ij->j", Xr.conj(), dMr @ Xr)
        xdk = np.einsum("ij,ij->j", Xr.conj(), dKr @ Xr)
        ds = -(s * s * xdm + xdk + s * dOm * xg) / den
        res[ok] = ds.imag / TWO_PI
    return res


def _layers_key(sh) -> tuple:
    """Cache key of the shaft's layers (their own materials do not scale with the shaft's E:
    with layers the key holds the shaft's E too, so K is never rescaled)."""
    if not sh.layers:
        return ()
    return (sh.material.E,) + tuple((np.asarray(ly.elements, int).tobytes(), np.asarray(ly.outer_d, float).tobytes(),
                                     np.asarray(ly.inner_d, float).tobytes(), ly.material.E, ly.material.G,
                                     ly.material.rho, ly.shear_coefficient) for ly in sh.layers)
