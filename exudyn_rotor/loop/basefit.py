"""A base fit of the tuning parameters p that cannot make the pairing worse (issue 9, item 1).

With frequencies only and p offsets of 10-20 %, the nearest-frequency pairing of the model
as given is itself wrong (torsion and ring modes move past bending modes), so no test made
on those pairs can accept the fit that would fix them. The base fit therefore finds p
globally, judged on ALL measured modes:

1. **Cost of a p** (:class:`SearchSpace`): the modes of K(p) = K0 + sum phi_k(p) K_k (the
   parametric matrices, one eigen-solve per p) are assigned to the measured modes by
   :func:`~exudyn_rotor.loop.pairing.robust_assignment` (Hungarian): Huber's rho of
   z = (f_model - f_meas) / sigma (constant ``HUBER_C``) plus a (1 - MAC) term where shapes
   exist, declared characters must agree, and a measured mode may stay unpaired at the
   fixed penalty rho(``Z_UNPAIRED``) (dropped peaks, merged close modes, modes an effect
   moved far); model modes the sensors cannot see stay unpaired for free. Total = robust
   pairs + unpaired penalties + the prior ln p ~ N(ln p_model, ``BASE_PRIOR_STD``^2).
2. **Search** (:func:`global_p_search`): a scrambled Sobol design of ``SEARCH_POINTS`` points
   in ln p within +-``SEARCH_HALF_WIDTH`` of the model's p is screened at a relative noise
   floor ``ANNEAL[0]``; the best ``SEARCH_STARTS`` points and the model's p are refined by
   ICP (:meth:`SearchSpace.icp`: assignment, robust Gauss-Newton step with the analytic
   eigen-derivatives, re-assignment, to a fixed point), annealed over the noise floors
   ``ANNEAL`` (wide first, the data's sigma last). The lowest total wins; the model as
   given competes unchanged, so the search never ends above it.
3. **Minority guard**: when the best p pairs fewer than ``SEARCH_MIN_PAIRED`` of the
   measured modes within ``Z_UNPAIRED`` std, the data are dominated by something p cannot
   explain (a large effect) and a p that matches a few modes by coincidence is no start
   for the candidates: p stays at the model's values.
4. **Pairs** at the chosen p (:func:`final_pairing`): by MAC with shapes (pair_for_fit),
   completed by frequency (:func:`fill_by_frequency`) where a measured mode was left
   unpaired or paired beyond ``Z_UNPAIRED`` std: model modes that do not move the sensors
   (:func:`silent_model_modes`) have no shape to compare, and a measured "shape" of such a
   mode is leakage or noise; else by the robust assignment with every other measured mode
   paired to the nearest free model mode (pair_robust), so modes an effect moved keep a
   partner for the candidates. In the search (step 1) silent modes are credited
   ``SILENT_MAC`` (paired by frequency, below any visible mode whose shape agrees).
5. **Robust fit** (Huber + prior) on all pairs from the searched p, accepted only if it does
   not raise the assignment cost of step 1 (else p stays at the searched values).
6. **Gate**: a pair whose frequency error exceeds ``GATE_Z`` standard deviations plus what
   the fitted parameters could still move that mode (the sensitivities times
   ``GATE_PRIOR`` prior standard deviations) plus ``GATE_REL`` of its frequency is dropped
   unless its shape confirms it (MAC >= ``GATE_MAC``). Dropped pairs and modes that lost
   the pair they had with the model as given are reported.
7. **Outliers**: standardised residuals of the robust fit beyond the Sidak-corrected
   two-sided ``OUTLIER_ALPHA`` level are listed.
8. The statistics (chi-square, BIC) need the least-squares minimum of the p-only model:
   a plain least-squares fit on the final pairs, started from the robust fit.

``rounds`` lists each search start (p at start and end, pairs, assignment cost, chosen)
and the robust fit on all pairs. Candidates (issue 9 item 2) are re-paired the same way
by :func:`repaired_fit`: ICP over p and the effect's parameters, then re-pairing at the
fitted model and refitting to a fixed point.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm, qmc

from ..analysis.modal import FAMILIES, classify, solve_modes
from ..assembly.system import assemble
from ..model.schema import RotorModel
from .effects.spin_speed import speed_offset
from .measured import MeasuredData, sensor_indices
from .pairing import (SILENT_REL, Z_UNPAIRED, Assignment, Pair, Pairing, pair_modes,
                      pair_robust, robust_assignment)
from .sensitivity import CachedAssembler, eigenvalue_derivatives, solve
from .updating import ASSUMED_REL_STD, RIGID_HZ, FitResult, Problem, Target

HUBER_C = 2.5          # Huber constant [standard deviations]
BASE_PRIOR_STD = 0.5   # prior std of ln p around the model's p
SEARCH_HALF_WIDTH = 0.3   # ln p half-width of the Sobol design around the model's p
SEARCH_POINTS = 128       # design points screened
SEARCH_STARTS = 4         # best design points refined (plus the model's p)
SEARCH_SEED = 20261215
SEARCH_BAND = 0.3         # model modes within this relative margin of the measured band
SEARCH_CLUSTER = 0.01     # model modes closer than this share a summed MAC in the search
ANNEAL = (0.005, 0.0015, 0.0)   # relative noise floors of the ICP stages (wide first)
ICP_ITER = 12
SEARCH_MIN_PAIRED = 0.5   # the searched p must pair this share of the measured modes
GUARD_REL = 1e-6          # a later fit may not raise the assignment cost by more
GATE_Z = 6.0
GATE_PRIOR = 3.0
GATE_REL = 0.02
GATE_MAC = 0.9
CONFIDENT_MAC = 0.8
SILENT_MAC = 0.5          # MAC credited in the search to a model mode silent at the sensors
OUTLIER_ALPHA = 0.005


# ---------------------------------------------------------------------------
# pairing and target
# ---------------------------------------------------------------------------
def sorted_groups(pairing: Pairing) -> Pairing:
    """Within each near-repeated model group (a 2-D subspace), assign the measured modes in
    frequency order: a repeated pair's basis is arbitrary, and a split measured pair
    (broken cyclic symmetry) keeps the order of its frequencies."""
    by_g = {}
    for p in pairing.pairs:
        if p.group is not None:
            by_g.setdefault(p.group, []).append(p)
    for ps in by_g.values():
        if len(ps) < 2:
            continue
        models = sorted((p.f_model, p.model_index) for p in ps)
        for p, (fm, mi) in zip(sorted(ps, key=lambda q: q.f_measured), models):
            p.f_model, p.model_index = fm, mi
    pairing.pairs.sort(key=lambda p: (p.f_measured, p.model_index))
    return pairing


def pair_for_fit(modal, data: MeasuredData) -> Pairing:
    """pair_modes with the frequency window widened to 25 % when the data have no shapes
    (then the declared character and the frequency order carry the pairing)."""
    tol = 0.15 if data.shapes is not None and len(data.sensors) else 0.25
    return sorted_groups(pair_modes(modal, data, freq_tol=tol))


def modal_of(model: RotorModel, speed_rpm: float):
    """Undamped modes of ``model`` (ModalResult) at the declared speed plus spin effects."""
    return solve_modes(assemble(model), speed_rpm + speed_offset(model), damped=False)


def confident(pairs, data: MeasuredData) -> list:
    """The pairs confirmed by a shape (MAC >= 0.8) or, without a shape, by a declared
    character or a frequency within 5 %."""
    char = {m.label: m.character for m in data.modes}
    return [p for p in pairs if (p.mac is not None and p.mac >= CONFIDENT_MAC)
            or (p.mac is None and (char.get(p.measured_label)
                                   or abs(p.f_model / p.f_measured - 1) < 0.05))]


def make_target(modal, pairing: Pairing, data: MeasuredData, speed_rpm: float,
                confident_only: bool = False, rel_std: float | None = None,
                exclude=()) -> Target:
    """Target of the paired (elastic) modes; sigma from std_hz or, when missing,
    ``rel_std`` (default the assumed 0.1 %) of the frequency. ``exclude``: measured labels
    left out (pairs rejected by the gate). ``confident_only``: only confident pairs (when
    at least 4)."""
    std = {m.label: m.std_hz for m in data.modes}
    ps = [p for p in pairing.pairs if p.f_model > RIGID_HZ and p.measured_label not in exclude]
    if confident_only:
        conf = confident(ps, data)
        if len(conf) >= 4:
            ps = conf
    fm = np.array([p.f_measured for p in ps])
    given = np.array([std.get(p.measured_label) or np.nan for p in ps], float)
    assumed = bool(np.any(np.isnan(given)))
    rs = ASSUMED_REL_STD if rel_std is None else float(rel_std)
    sig = np.where(np.isnan(given), rs * fm, given)
    idx = [p.model_index - 1 for p in ps]
    shapes = np.column_stack([modal.modes[i].shape for i in idx]) if idx else np.zeros((0, 0))
    sidx, mshapes = None, None
    if data.shapes is not None and len(data.sensors):
        sidx = sensor_indices(data.sensors)
        cols = [data.index_of(p.measured_label) for p in ps]
        mshapes = np.asarray(data.shapes, complex)[:, cols]
    return Target(f_meas=fm, sigma=sig, labels=[p.measured_label for p in ps],
                  speed_rpm=speed_rpm, ref_shapes=shapes,
                  ref_freq=np.array([modal.modes[i].frequency_hz for i in idx]),
                  mac=[p.mac for p in ps], sigma_assumed=assumed, sensor_idx=sidx,
                  meas_shapes=mshapes)


# ---------------------------------------------------------------------------
# the guarded fit
# ---------------------------------------------------------------------------
def huber_cost(z: np.ndarray, c: float = HUBER_C) -> float:
    """sum rho(z): z^2 inside |z| <= c, 2 c |z| - c^2 outside."""
    a = np.abs(np.asarray(z, float))
    return float(np.sum(np.where(a <= c, a * a, 2.0 * c * a - c * c)))


@dataclass
class BaseFit:
    """Outcome of the guarded base fit (see the module docstring)."""

    target: Target               # the final pairs (gated)
    pairing: Pairing             # pairing with the fitted model
    fit: FitResult               # least-squares p-only fit on ``target`` (statistics)
    robust_fit: FitResult        # robust p-only fit (start values, outliers)
    nominal_modal: object
    nominal_pairing: Pairing
    rounds: list = field(default_factory=list)       # per round: n pairs, C0 cost, accepted
    gated: list = field(default_factory=list)        # pairs rejected by the gate
    lost: list = field(default_factory=list)         # modes paired with the model as given, not now
    outliers: list = field(default_factory=list)     # label, f, z of the robust fit
    messages: list = field(default_factory=list)
    search: object = None                            # SearchResult of the global search
    full_target: Target | None = None                # all pairs, the gated ones included
    full_fit: FitResult | None = None                # least-squares p-only fit on ``full_target``


def data_sigma(data: MeasuredData, rel_std: float | None = None, sigma_of: dict | None = None):
    """Standard deviation [Hz] of every measured mode: ``sigma_of[label]`` where given (a
    target's), else std_hz, else ``rel_std`` (default the assumed 0.1 %) of the frequency."""
    rs = ASSUMED_REL_STD if rel_std is None else float(rel_std)
    so = sigma_of or {}
    return np.array([so.get(m.label) or m.std_hz or rs * m.frequency_hz for m in data.modes], float)


class SearchSpace:
    """The p-only model as a function of theta = ln p for the global search: one weighted
    sum of the parametric matrices and one eigen-solve per point (cached), the measured
    modes' noise, the admissibility from declared characters and the MAC at the sensors."""

    def __init__(self, model: RotorModel, data: MeasuredData, speed: float,
                 asm: CachedAssembler, rel_std: float | None = None, problem: Problem | None = None,
                 sigma_of: dict | None = None):
        n = model.n_dof
        dummy = Target(np.ones(1), np.ones(1), ["-"], speed, np.zeros((n, 1)), np.ones(1))
        self.model = model
        # ``problem``: a fit with effects (its parameters are theta); default p only
        self.pb = problem or Problem(model, dummy, assembler=asm, base_prior_std=BASE_PRIOR_STD)
        self.pm = self.pb.parametric_matrices()
        self.asm = asm
        self.f = data.frequencies()
        self.sigma = data_sigma(data, rel_std, sigma_of)
        self.band = (self.f.min() * (1.0 - SEARCH_BAND), self.f.max() * (1.0 + SEARCH_BAND))
        self.chars = [m.base_character for m in data.modes]
        self.need_char = any(c is not None for c in self.chars)
        self.sidx = self.S = None
        if data.shapes is not None and len(data.sensors):
            S = np.asarray(data.shapes, complex)
            ok = np.sum(~np.isnan(S), axis=0) >= 3
            if ok.any():
                self.sidx, self.S, self.shape_ok = sensor_indices(data.sensors), S, ok
        self._cache: dict = {}
        self._char_parts = None
        self.n_solves = 0

    # ---- model side --------------------------------------------------------
    def state(self, theta):
        """(ModalState, positions of the elastic modes in the band, MAC or None, allowed or None)."""
        key = np.round(np.asarray(theta, float), 12).tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        pb = self.pb
        if self.pm is not None:
            M, G, K = self.pm.matrices(theta)
            st = solve(M, G, K, pb.speed_of(theta))
        else:
            m = pb.model(theta)
            M, G, K = self.asm.matrices(m)
            st = solve(M, G, K, pb.speed(m))
        self.n_solves += 1
        f = st.freq_hz
        pos = np.nonzero((f > RIGID_HZ) & (f >= self.band[0]) & (f <= self.band[1]))[0]
        mac = self._mac(st.shapes[:, pos], f[pos]) if self.S is not None else None
        allowed = self._allowed(theta, st, pos) if self.need_char else None
        if len(self._cache) > 4000:
            self._cache.clear()
        out = self._cache[key] = (st, pos, mac, allowed)
        return out

    def _mac(self, X, f):
        """MAC (n_meas, n_model) at the sensors; members of a near-repeated model cluster
        share their summed MAC (a subspace); NaN where the measured shape is unusable."""
        Xs = X[self.sidx, :]
        S = self.S
        out = np.full((S.shape[1], Xs.shape[1]), np.nan)
        # modes that do not move the sensors (round-off there) have no shape to compare
        amp = np.abs(Xs).max(axis=0) / np.maximum(np.abs(X).max(axis=0), 1e-300)
        silent = (amp < 1e-6) | (amp < SILENT_REL * (float(np.median(amp)) if amp.size else 0.0))
        for r in np.flatnonzero(self.shape_ok):
            v = ~np.isnan(S[:, r])
            m = S[v, r]
            A = Xs[v, :]
            den = np.real(np.vdot(m, m)) * np.sum(np.abs(A) ** 2, axis=0)
            out[r] = np.abs(m.conj() @ A) ** 2 / np.maximum(den, 1e-300)
        out[:, silent] = 0.0         # not part of a cluster's subspace
        cl = np.zeros(len(f), int)
        for k in range(1, len(f)):
            cl[k] = cl[k - 1] + (0 if f[k] - f[k - 1] < SEARCH_CLUSTER * f[k] else 1)
        for c in np.unique(cl):
            mem = cl == c
            if mem.sum() > 1:
                out[:, mem] = np.minimum(np.nansum(out[:, mem], axis=1, keepdims=True), 1.0)
        out[~self.shape_ok] = np.nan
        # a mode the sensors cannot see may pair by frequency (a measured "shape" of it is
        # leakage or noise), credited the least admissible agreement: a visible mode whose
        # shape agrees wins over it at the same frequency
        out[np.ix_(self.shape_ok, silent)] = SILENT_MAC
        return out

    def characters(self, theta, st, pos) -> list[str]:
        """Table-1 character (analysis.modal.classify) of the modes ``pos`` at ``theta``."""
        if self._char_parts is None:
            sysm = assemble(self.model)
            self._char_parts = (sysm.M, sysm.parts["rings"].M,
                                sysm.parts["bars"].K if "bars" in sysm.parts else None)
        M, Mr, _ = self._char_parts
        X = st.shapes[:, pos]
        n = M.shape[0]

        def q(A, Y, Z=None):
            Z = Y if Z is None else Z
            return np.real(np.einsum("ij,ij->j", np.conj(Z), A @ Y))
        tot = np.maximum(q(M, X), 1e-300)
        fam = {}
        for name, dofs in FAMILIES.items():
            mk = np.zeros(n, bool)
            for d in dofs:
                mk[d::6] = True
            fam[name] = q(M, np.where(mk[:, None], X, 0)) / tot
        ring = q(Mr, X) / tot
        Kb = self.bars_stiffness(theta)
        bars = (q(Kb, X) / np.maximum(q(st.K, X), 1e-300)) if Kb is not None else np.zeros(len(pos))
        out = []
        for k, i in enumerate(pos):
            sh = {"dof": {nm: float(v[k]) for nm, v in fam.items()},
                  "kinetic": {"rings": float(ring[k])}, "strain": {"bars": float(bars[k])}}
            out.append(classify(float(st.freq_hz[i]), sh))
        return out

    def bars_stiffness(self, theta):
        """K of the end bars at ``theta``: the base tuning's p3 features (1/p3, p3^-2, p3^-3,
        BaseTuning.features) of the parametric matrices; None without them."""
        if self.pm is None or self.pm.A.shape[0] < 6 or not self.pb.base_params:
            return None
        phi = self.pb.features(theta)
        return np.tensordot(phi[3:6], self.pm.A[3:6, 2], axes=1)

    def _allowed(self, theta, st, pos):
        ch = self.characters(theta, st, pos)
        return np.array([[c is None or c == mc for mc in ch] for c in self.chars], bool)

    def jacobian(self, theta, st, idx) -> np.ndarray:
        """d f / d theta (len(idx), 3) [Hz] of the modes ``idx`` (analytic eigen-derivatives)."""
        if self.pm is not None:
            dm = self.pm.derivatives(theta)
        else:
            dm = self.pb.derivative_matrices(theta, self.pb.model(theta), st)
        J = np.zeros((len(idx), len(theta)))
        for j, (dM, dK, dsp) in enumerate(dm):
            J[:, j] = eigenvalue_derivatives(st, idx, dM, dK, dspeed_rpm=dsp)
        return J

    # ---- cost --------------------------------------------------------------
    def prior_cost(self, theta) -> float:
        return float(np.sum(((np.asarray(theta) - self.pb.theta_prior) / self.pb.prior_std) ** 2))

    def assign(self, theta, floor: float = 0.0, pair_all: float | None = None):
        """(Assignment incl. the prior in ``total``, state, positions, sigma used)."""
        st, pos, mac, allowed = self.state(theta)
        sig = np.maximum(self.sigma, floor * self.f)
        a = robust_assignment(st.freq_hz[pos], self.f, sig, c=HUBER_C, allowed=allowed, mac=mac,
                              pair_all_tol=pair_all)
        a.total += self.prior_cost(theta)
        return a, st, pos, sig

    def icp(self, theta, floors=ANNEAL, max_iter: int = ICP_ITER):
        """Assignment and robust (Huber + prior) Gauss-Newton steps in turn, to a fixed
        point, for each relative noise floor of ``floors`` (annealing: wide first).
        Returns (theta, Assignment at the last floor)."""
        th = np.array(theta, float)
        P = 1.0 / self.pb.prior_std ** 2
        a = None
        for fl in floors:
            a, st, pos, sig = self.assign(th, fl)
            mu = 1e-3
            for _ in range(max_iter):
                if a.n_paired == 0:
                    break
                rows, idx = a.rows, pos[a.cols]
                z = (st.freq_hz[idx] - self.f[rows]) / sig[rows]
                w = np.where(np.abs(z) <= HUBER_C, 1.0, HUBER_C / np.maximum(np.abs(z), 1e-300))
                J = self.jacobian(th, st, idx) / sig[rows, None]
                A = J.T @ (w[:, None] * J) + np.diag(P)
                g = J.T @ (w * z) + P * (th - self.pb.theta_prior)
                better = False
                for _ in range(6):
                    try:
                        step = -np.linalg.solve(A + mu * np.diag(np.diag(A)), g)
                    except np.linalg.LinAlgError:
                        mu *= 10.0
                        continue
                    tn = np.clip(th + step, self.pb.lo, self.pb.hi)
                    an, stn, posn, _ = self.assign(tn, fl)
                    if an.total < a.total - 1e-9 * max(a.total, 1.0):
                        th, a, st, pos = tn, an, stn, posn
                        mu = max(mu / 10.0, 1e-6)
                        better = True
                        break
                    mu *= 10.0
                if not better or np.max(np.abs(step)) < 1e-6:
                    break
        return th, a


@dataclass
class SearchResult:
    """The global search of p: best theta = ln p, its assignment cost and the starts."""

    theta: np.ndarray
    total: float
    total_as_given: float
    assignment: Assignment
    starts: list = field(default_factory=list)
    n_solves: int = 0


def global_p_search(space: SearchSpace) -> SearchResult:
    """Multi-start search of p (module docstring, step 1): a scrambled Sobol design of
    ``SEARCH_POINTS`` points in ln p within +-``SEARCH_HALF_WIDTH`` of the model's p is
    screened by the robust assignment cost at a relative noise floor ``ANNEAL[0]``; the
    best ``SEARCH_STARTS`` points and the model's own p are refined by :meth:`SearchSpace.icp`;
    the lowest total (robust pairs + unpaired penalties + prior) at the data's noise wins.
    The model as given competes unchanged, so the result is never worse than it."""
    th0 = space.pb.theta_prior.copy()
    a0, *_ = space.assign(th0)
    d = len(th0)
    u = qmc.Sobol(d=d, scramble=True, seed=SEARCH_SEED).random(SEARCH_POINTS)
    pts = th0[None, :] + SEARCH_HALF_WIDTH * (2.0 * u - 1.0)
    scr = sorted(((space.assign(t, ANNEAL[0])[0].total, k) for k, t in enumerate(pts)))
    starts = [th0] + [pts[k] for _, k in scr[:SEARCH_STARTS]]
    best = (a0.total, th0, a0, "model as given (unchanged)")
    log = [{"start": "model as given", "p_start": np.exp(th0).tolist(), "p_end": np.exp(th0).tolist(),
            "total": a0.total, "n_pairs": a0.n_paired}]
    for k, t in enumerate(starts):
        th, a = space.icp(t)
        lab = "model's p" if k == 0 else f"design point {k}"
        log.append({"start": lab, "p_start": np.exp(t).tolist(), "p_end": np.exp(th).tolist(),
                    "total": a.total, "n_pairs": a.n_paired})
        if a.total < best[0] - 1e-9:
            best = (a.total, th, a, lab)
    for row in log:
        row["chosen"] = bool(np.allclose(row["p_end"], np.exp(best[1])) and row["total"] == best[0])
    return SearchResult(theta=best[1], total=best[0], total_as_given=a0.total,
                        assignment=best[2], starts=log, n_solves=space.n_solves)


def _gate(fit: FitResult, target: Target) -> list[int]:
    """Indices of target modes whose error is far beyond what p can still explain."""
    pb = Problem(fit.model, target)
    try:
        J = pb.jacobian(pb.theta_prior, fit.model, fit.state, fit.indices)
    except Exception:  # pragma: no cover - a gate must never break the fit
        return []
    reach = np.sqrt(np.sum((J * (GATE_PRIOR * pb.prior_std)[None, :]) ** 2, axis=1))
    err = np.abs(fit.f_model - target.f_meas)
    lim = GATE_Z * target.sigma + reach + GATE_REL * target.f_meas
    macs = [q if q is not None else 0.0 for q in (target.mac or [None] * target.n)]
    return [i for i in range(target.n) if err[i] > lim[i] and macs[i] < GATE_MAC]


def _outliers(fit: FitResult, target: Target) -> list[dict]:
    z = (fit.f_model - target.f_meas) / target.sigma
    n = max(target.n, 1)
    zc = float(norm.isf(0.5 * (1.0 - (1.0 - OUTLIER_ALPHA) ** (1.0 / n))))
    return [{"measured": target.labels[i], "f_measured": float(target.f_meas[i]),
             "f_model": float(fit.f_model[i]), "z": float(z[i]), "z_critical": zc}
            for i in range(target.n) if abs(z[i]) > zc]


def silent_model_modes(modal, data: MeasuredData) -> set:
    """1-based indices of the elastic model modes that do not move the sensors: largest
    sensor amplitude below 1e-6 of the mode's largest amplitude (round-off) or below
    ``SILENT_REL`` of the median over the elastic modes in the measured band."""
    if data.shapes is None or not len(data.sensors) or not data.modes:
        return set()
    idx = sensor_indices(data.sensors)
    f = data.frequencies()
    lo, hi = f.min() * (1.0 - SEARCH_BAND), f.max() * (1.0 + SEARCH_BAND)
    el = [m for m in modal.modes if m.frequency_hz > RIGID_HZ and m.character != "rigid body"]
    amp = np.array([np.abs(np.asarray(m.shape)[idx]).max() / max(np.abs(m.shape).max(), 1e-300)
                    for m in el])
    band = np.array([lo <= m.frequency_hz <= hi for m in el], bool)
    med = float(np.median(amp[band])) if band.any() else 0.0
    return {m.index for m, a in zip(el, amp) if a < 1e-6 or a < SILENT_REL * med}


def _mac_at_sensors(shape, measured, sidx) -> float | None:
    v = ~np.isnan(measured)
    if v.sum() < 2:
        return None
    a, m = np.asarray(shape)[sidx][v], measured[v]
    den = float(np.real(np.vdot(a, a) * np.vdot(m, m)))
    return float(abs(np.vdot(a, m)) ** 2 / den) if den > 0 else None


def fill_by_frequency(pairing: Pairing, modal, data: MeasuredData, sigma) -> Pairing:
    """With shapes: the measured modes the MAC left unpaired, or paired beyond
    ``Z_UNPAIRED`` standard deviations, are assigned again (robust assignment by frequency
    and declared character) among the model modes the sensors cannot see and the partners
    of those far pairs. A measured "shape" of a mode the sensors do not see is leakage or
    noise (it may look like a visible neighbour's shape, MAC 0.99, tens of std away in
    frequency); its frequency is the information. Far pairs that find no partner within
    ``Z_UNPAIRED`` are kept (the candidates need a partner for modes an effect moved); a
    far pair is reconsidered only when its model mode lies within ``Z_UNPAIRED`` std of a
    measured mode the MAC left unpaired."""
    if data.shapes is None or not len(data.sensors) or not pairing.pairs:
        return pairing
    sig = {m.label: s for m, s in zip(data.modes, np.asarray(sigma, float))}
    # a far pair is reconsidered only where it holds the partner of a measured mode the MAC
    # left unpaired (two measured modes with one shape; e.g. the v and w modes of a pair
    # seen by v sensors only); a far pair alone is a mode an effect moved and keeps its partner
    free = [m for m in data.modes if m.label in set(pairing.unpaired_measured)]
    far = [p for p in pairing.pairs
           if abs(p.f_model - p.f_measured) > Z_UNPAIRED * sig[p.measured_label]
           and any(abs(p.f_model - m.frequency_hz) <= Z_UNPAIRED * sig[m.label] for m in free)]
    pool_meas = [m for m in data.modes if m.label in set(pairing.unpaired_measured)
                 | {p.measured_label for p in far}]
    if not pool_meas:
        return pairing
    keep = [p for p in pairing.pairs if p not in far]
    used = {p.model_index for p in keep}
    silent = silent_model_modes(modal, data)
    pool_mod = sorted((silent | {p.model_index for p in far}) - used)
    if not pool_mod:
        return pairing
    fk = np.array([modal.modes[k - 1].frequency_hz for k in pool_mod])
    allowed = np.array([[m.base_character is None or m.base_character == modal.modes[k - 1].character
                         for k in pool_mod] for m in pool_meas], bool)
    a = robust_assignment(fk, np.array([m.frequency_hz for m in pool_meas]),
                          np.array([sig[m.label] for m in pool_meas]), c=HUBER_C, allowed=allowed)
    if a.n_paired == 0:
        return pairing
    group_of = {k: g for g, ks in pairing.groups.items() for k in ks}
    sidx = sensor_indices(data.sensors)
    S = np.asarray(data.shapes, complex)
    new = []
    for j, i in zip(a.rows, a.cols):
        mm, k = pool_meas[j], pool_mod[i]
        md = modal.modes[k - 1]
        q = None if k in silent else _mac_at_sensors(md.shape, S[:, data.index_of(mm.label)], sidx)
        new.append(Pair(model_index=k, measured_label=mm.label, f_model=float(md.frequency_hz),
                        f_measured=float(mm.frequency_hz), mac=q, group=group_of.get(k), mac_mode=q))
    taken_m = {p.measured_label for p in new}
    taken_k = {p.model_index for p in new}
    kept_far = [p for p in far if p.measured_label not in taken_m and p.model_index not in taken_k]
    pairs = sorted(keep + new + kept_far, key=lambda p: (p.f_measured, p.model_index))
    paired = {p.measured_label for p in pairs}
    used_k = {p.model_index for p in pairs}
    return Pairing(pairs=pairs,
                   unpaired_model=[k for k in pairing.unpaired_model + [p.model_index for p in far]
                                   if k not in used_k],
                   unpaired_measured=[m.label for m in data.modes if m.label not in paired],
                   groups=pairing.groups)


def final_pairing(modal, data: MeasuredData, sigma) -> Pairing:
    """Pairs at the fitted p: by MAC (pair_for_fit) with shapes, completed by frequency
    (fill_by_frequency) for modes the MAC left unpaired or paired far beyond the noise;
    else by the robust frequency assignment (pair_robust) that pairs every mode it can."""
    if data.shapes is not None and len(data.sensors):
        return sorted_groups(fill_by_frequency(pair_for_fit(modal, data), modal, data, sigma))
    return sorted_groups(pair_robust(modal, data, sigma, c=HUBER_C))


def guarded_base_fit(model: RotorModel, data: MeasuredData, speed: float,
                     asm: CachedAssembler, rel_std: float | None = None) -> BaseFit:
    """The guarded base fit of p (module docstring). ``rel_std``: relative noise used
    where the data give no std_hz."""
    msgs = []
    modal0 = modal_of(model, speed)
    pairing0 = pair_for_fit(modal0, data)
    space = SearchSpace(model, data, speed, asm, rel_std)
    sr = global_p_search(space)
    rounds = [{"round": k, "note": r["start"], "p_start": r["p_start"], "p_end": r["p_end"],
               "n_pairs": r["n_pairs"], "assignment_cost": r["total"], "accepted": r["chosen"]}
              for k, r in enumerate(sr.starts)]
    minority = False
    if sr.assignment.n_paired < max(SEARCH_MIN_PAIRED * len(data.modes), min(4, len(data.modes))) \
            and not np.allclose(sr.theta, space.pb.theta_prior):
        # p alone pairs only a minority of the modes: the data are dominated by something
        # p cannot explain, and a p matching a few modes by coincidence is no start for
        # the candidates; keep the model's p
        msgs.append(f"base fit: the best p pairs only {sr.assignment.n_paired} of "
                    f"{len(data.modes)} measured modes within {Z_UNPAIRED:g} std; p kept at "
                    "the model's values as the candidates' start")
        sr.theta, sr.total = space.pb.theta_prior.copy(), sr.total_as_given
        minority = True
    modal = modal_of(space.pb.model(sr.theta), speed)
    pairing = final_pairing(modal, data, space.sigma)
    full = make_target(modal, pairing, data, speed, rel_std=rel_std)
    if full.n == 0:
        return BaseFit(target=full, pairing=pairing, fit=None, robust_fit=None,
                       nominal_modal=modal0, nominal_pairing=pairing0, rounds=rounds)

    def robust(target, theta0, max_iter=40):
        return Problem(model, target, assembler=asm, robust=HUBER_C,
                       base_prior_std=BASE_PRIOR_STD).fit(theta0=theta0, max_iter=max_iter)

    rf = robust(full, sr.theta, max_iter=0 if minority else 40)
    cost_rf = space.assign(rf.theta)[0].total
    ok = cost_rf <= sr.total * (1.0 + GUARD_REL) + 1e-9
    rounds.append({"round": len(rounds), "note": "robust fit on all pairs at the searched p",
                   "p_start": np.exp(sr.theta).tolist(), "p_end": rf.values[:3].tolist(),
                   "n_pairs": full.n, "assignment_cost": cost_rf, "accepted": bool(ok)})
    if not ok:
        msgs.append(f"the robust fit on all {full.n} pairs raised the assignment cost of the "
                    f"measured modes ({cost_rf:.1f} > {sr.total:.1f}): p kept at the searched values")
        rf = robust(full, sr.theta, max_iter=0)
    if sr.total < sr.total_as_given - 1e-9 and not np.allclose(sr.theta, space.pb.theta_prior):
        msgs.append("base fit: p searched globally (" + ", ".join(
            f"p{k + 1} = {v:.3g}" for k, v in enumerate(np.exp(sr.theta))) +
            f"); assignment cost {sr.total:.1f} vs {sr.total_as_given:.1f} with the model as given")
    gated_i = _gate(rf, full)
    gated = [{"measured": full.labels[i], "f_measured": float(full.f_meas[i]),
              "f_model": float(rf.f_model[i]),
              "rel_error": float(rf.f_model[i] / full.f_meas[i] - 1.0),
              "reason": "frequency error far beyond what the tuning parameters can explain "
                        "and not confirmed by a shape"} for i in gated_i]
    ungated, ungated_rf = full, rf
    if gated_i:
        full = make_target(modal, pairing, data, speed, rel_std=rel_std,
                           exclude={g["measured"] for g in gated})
        rf = robust(full, rf.theta)
    outl = _outliers(rf, full) if full.n else []
    ls = Problem(model, full, assembler=asm, base_prior_std=BASE_PRIOR_STD).fit(theta0=rf.theta)
    cost_ref = space.assign(rf.theta)[0].total
    cost_ls = space.assign(ls.theta)[0].total
    if cost_ls > cost_ref * (1.0 + GUARD_REL) + 1e-9:
        # the plain least-squares fit is pulled by the modes a missing effect moves (p
        # absorbing the effect along weakly identified directions): keep the guarded p and
        # evaluate the statistics there
        msgs.append(f"the least-squares refit of p raised the assignment cost of the measured "
                    f"modes ({cost_ls:.1f} > {cost_ref:.1f}): p kept at " + ", ".join(
                        f"p{k + 1} = {v:.3g}" for k, v in enumerate(np.exp(rf.theta))))
        ls = Problem(model, full, assembler=asm, base_prior_std=BASE_PRIOR_STD).fit(
            theta0=rf.theta, max_iter=0)
    full_fit = ls
    if gated_i:
        # the gated modes are a residual too (a large effect moves exactly those): the
        # p-only statistics on all pairs, for candidates that may re-pair and explain them
        full_fit = _guarded_ls(model, ungated, asm, ungated_rf.theta, space)
    now = set(full.labels)
    lost = [{"measured": p.measured_label, "f_measured": p.f_measured,
             "model_mode_as_given": int(p.model_index)}
            for p in pairing0.pairs if p.measured_label not in now]
    return BaseFit(target=full, pairing=pairing, fit=ls, robust_fit=rf,
                   nominal_modal=modal0, nominal_pairing=pairing0, rounds=rounds,
                   gated=gated, lost=lost, outliers=outl, messages=msgs, search=sr,
                   full_target=ungated if gated_i else full, full_fit=full_fit)


def _guarded_ls(model, target, asm, theta0, space) -> FitResult:
    """Least-squares p-only fit on ``target`` from ``theta0``; kept at ``theta0`` when it
    raises the assignment cost of the measured modes."""
    ls = Problem(model, target, assembler=asm, base_prior_std=BASE_PRIOR_STD).fit(theta0=theta0)
    if space.assign(ls.theta)[0].total > space.assign(theta0)[0].total * (1.0 + GUARD_REL) + 1e-9:
        ls = Problem(model, target, assembler=asm, base_prior_std=BASE_PRIOR_STD).fit(
            theta0=theta0, max_iter=0)
    return ls


# ---------------------------------------------------------------------------
# candidates: re-pairing when an effect moves modes a lot (issue 9 item 2)
# ---------------------------------------------------------------------------
CAND_ICP_ITER = 8
CAND_ANNEAL = (0.02, 0.004, 0.0)   # wider first: an effect may move modes by 10 %
REPAIR_MIN = 1.0      # an ICP start must lower the assignment cost by this [z^2 units]
REPAIR_ROUNDS = 3     # re-pair and refit rounds of a candidate


def repaired_fit(model: RotorModel, data: MeasuredData, target: Target, effects: list,
                 fit: FitResult, asm: CachedAssembler, starts=()) -> tuple | None:
    """A candidate (p plus ``effects`` [(Effect, choice)]) re-paired: where the problem has
    parametric matrices, an ICP search (SearchSpace.icp) from the candidate's fitted theta
    and ``starts`` on the robust assignment cost of all measured modes; then, to a fixed
    point (``REPAIR_ROUNDS``), the modes are paired again at the model (final_pairing),
    restricted to ``target``'s modes, and the candidate refitted (least squares) on those
    pairs. Returns (FitResult, Target) when that has the same measured modes and a lower
    chi-square than ``fit``, else None."""
    if data is None or target.n == 0:
        return None
    pb = Problem(model, target, effects=effects, assembler=asm)
    th = np.asarray(fit.theta, float)
    if pb.parametric_matrices() is not None:
        sig_of = dict(zip(target.labels, target.sigma))
        space = SearchSpace(model, data, target.speed_rpm, asm, problem=pb, sigma_of=sig_of)
        a_fit = space.assign(th)[0].total
        best = (a_fit, th)
        for t in [th, *starts]:
            tt, a = space.icp(np.clip(np.asarray(t, float), pb.lo, pb.hi), floors=CAND_ANNEAL,
                              max_iter=CAND_ICP_ITER)
            if a.total < best[0] - REPAIR_MIN:
                best = (a.total, tt)
        th = best[1]
    sigma = data_sigma(data, None, dict(zip(target.labels, target.sigma)))
    keep = set(target.labels)
    out, cur = None, fit
    for _ in range(REPAIR_ROUNDS):
        modal = modal_of(pb.model(th), target.speed_rpm)
        pairing = final_pairing(modal, data, sigma)
        new = make_target(modal, pairing, data, target.speed_rpm,
                          exclude={m.label for m in data.modes if m.label not in keep})
        if new.labels != target.labels:
            break
        new = Target(target.f_meas, target.sigma, target.labels, target.speed_rpm, new.ref_shapes,
                     new.ref_freq, new.mac, target.sigma_assumed, target.sensor_idx,
                     target.meas_shapes)
        r = Problem(model, new, effects=effects, assembler=asm).fit(theta0=th)
        if r.chi2 >= cur.chi2 - 1e-6:
            break
        out, cur, th = (r, new), r, r.theta
    return out


def effect_search(model: RotorModel, data: MeasuredData, target: Target, effects: list,
                  asm: CachedAssembler) -> tuple | None:
    """A candidate's own base search: :func:`global_p_search` on the model WITH ``effects``
    (theta = ln p and the effect parameters, the same Sobol design, ICP and robust
    assignment of all measured modes as the base fit), then pairs at its best point
    (:func:`final_pairing`) restricted to ``target``'s modes and a least-squares fit on
    them. An effect that moves every mode of a family (shear flexibility lowers each
    bending mode by 1-2 %) leaves no pairs for the base fit's p to start a candidate from:
    the base search then pairs only a few modes, or p absorbs the effect; searched with
    the effect on, the same data pair at once. Returns (FitResult, Target) with the
    target's labels, else None."""
    if data is None or target.n == 0:
        return None
    # the search needs no pairs (``target`` may come from another mesh of the same rotor)
    free = Target(target.f_meas, target.sigma, target.labels, target.speed_rpm,
                  np.zeros((model.n_dof, target.n)), target.f_meas)
    pb = Problem(model, free, effects=effects, assembler=asm)
    space = SearchSpace(model, data, target.speed_rpm, asm, problem=pb,
                        sigma_of=dict(zip(target.labels, target.sigma)))
    sr = global_p_search(space)
    modal = modal_of(pb.model(sr.theta), target.speed_rpm)
    pairing = final_pairing(modal, data, space.sigma)
    keep = set(target.labels)
    new = make_target(modal, pairing, data, target.speed_rpm,
                      exclude={m.label for m in data.modes if m.label not in keep})
    if new.labels != target.labels:
        return None
    new = Target(target.f_meas, target.sigma, target.labels, target.speed_rpm, new.ref_shapes,
                 new.ref_freq, new.mac, target.sigma_assumed, target.sensor_idx,
                 target.meas_shapes)
    return Problem(model, new, effects=effects, assembler=asm).fit(theta0=sr.theta), new
