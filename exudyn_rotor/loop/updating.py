"""Model updating: Levenberg-Marquardt on (log-)parameters with a Tikhonov prior (step 3).

The fitted quantities are the paired measured frequencies. With sigma_i the measurement
standard deviation (``std_hz``, or an assumed 0.1 % of the frequency when missing) the
least-squares problem is

    min_theta  sum_i ((f_i(theta) - f_i^meas) / sigma_i)^2 + sum_j ((theta_j - theta_j^0) / s_j)^2

theta are the fitted coordinates of :class:`~exudyn_rotor.loop.effects.Param`: ln(value) for
scale factors, value/scale for amounts whose absent value is 0; the second sum is the
Tikhonov regularisation toward the nominal model with prior standard deviations s_j.
Bounds are enforced by projection. The Jacobian uses the analytic eigenvalue derivatives of
:mod:`exudyn_rotor.loop.sensitivity` (derivative matrices by a forward difference of the
assembled matrices). Model modes are followed through the iterations by mass-weighted
overlap with the previous accepted shapes (subspaces for near-repeated modes), so the
pairing chosen at the start is kept.

After convergence: parameter covariance C = s2 (J_w^T J_w + P)^-1 (J_w the weighted data
Jacobian, P the prior precision, s2 = max(1, chi2 / (n - k)) the estimated noise factor),
standard deviations, 95 % confidence intervals (asymmetric for log parameters) and the
leave-one-out prediction errors of the fitted modes (linearised PRESS, z_i / (1 - h_ii)), and the
identifiability check: the SVD of J_w with columns scaled to one prior standard deviation;
a parameter is *not identified* when it loads a direction whose singular value is small
(< 1, i.e. one prior std moves the fit by less than one sigma, or < 1e-6 of the largest),
when the data shrink its prior std by less than half, or when |correlation| > 0.95 with
another parameter, or when its value is pinned at a bound.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..model.schema import RotorModel
from .effects import BaseTuning, Effect, Param
from .effects.spin_speed import speed_offset
from .sensitivity import CachedAssembler, ModalState, eigenvalue_derivatives, solve

#: relative frequency noise assumed when the data give no std_hz
ASSUMED_REL_STD = 1.0e-3
#: model modes below this frequency [Hz] are rigid-body modes
RIGID_HZ = 1.0
#: a model mode whose largest sensor amplitude is below this share of its largest amplitude
#: does not move the sensors (round-off there): no shape to compare when tracking
SILENT_ROUNDOFF = 1e-6
CORR_MAX = 0.95
FD_STEP = 1e-6
#: derivative matrices are reused between LM steps while theta moved less than this (the
#: eigenvector part of the Jacobian is always fresh; the final Jacobian is exact)
DMAT_REUSE = 0.05
#: use parametric matrices (ParametricMatrices) where every effect declares features
PARAMETRIC = True
#: largest relative error of the parametric decomposition at its check point
PM_TOL = 1e-9
#: a step whose predicted chi-square decrease is below this share of the cost is not tried
PRED_TOL = 1e-7


@dataclass
class Target:
    """The measured frequencies a fit compares with, and where to find them in the model.

    f_meas, sigma [Hz] (n,); labels: measured mode labels; speed_rpm: declared test speed;
    ref_shapes (n_dof, n): the paired model modes' full shapes at the start (for tracking);
    ref_freq (n,) [Hz]; mac: pairing MAC per mode (None allowed); sigma_assumed: True when
    sigma is the assumed 0.1 %.
    """

    f_meas: np.ndarray
    sigma: np.ndarray
    labels: list
    speed_rpm: float
    ref_shapes: np.ndarray
    ref_freq: np.ndarray
    mac: list = field(default_factory=list)
    sigma_assumed: bool = False
    sensor_idx: np.ndarray | None = None      # global 0-based DOF index of each sensor
    meas_shapes: np.ndarray | None = None     # (n_sensors, n) complex, NaN = not measured

    @property
    def n(self) -> int:
        return len(self.f_meas)

    def with_refs(self, shapes: np.ndarray, freqs: np.ndarray) -> "Target":
        """The same measured modes with new model-side reference shapes/frequencies."""
        return Target(self.f_meas, self.sigma, self.labels, self.speed_rpm, shapes, freqs,
                      self.mac, self.sigma_assumed, self.sensor_idx, self.meas_shapes)


def _sensor_mac(X: np.ndarray, sensor_idx, meas: np.ndarray):
    """MAC (n_target, n_modes) of the measured shapes with the model shapes at the sensors.

    Rows whose measured shape has fewer than 2 sensors are NaN (no shape information).
    """
    out = np.full((meas.shape[1], X.shape[1]), np.nan)
    Xs = X[sensor_idx, :]
    for r in range(meas.shape[1]):
        v = ~np.isnan(meas[:, r])
        if v.sum() < 2:
            continue
        m = meas[v, r]
        A = Xs[v, :]
        num = np.abs(m.conj() @ A) ** 2
        den = np.real(np.vdot(m, m)) * np.sum(np.abs(A) ** 2, axis=0)
        out[r] = num / np.maximum(den, 1e-300)
    return out


def track(state: ModalState, ref_shapes: np.ndarray, ref_freq: np.ndarray,
          repeated_tol: float = 1e-3, target: "Target | None" = None) -> np.ndarray:
    """0-based model mode index for each target mode.

    Score of (target r, model mode j): the MAC of the measured shape with the model shape
    at the sensors when the target has a measured shape (the pairing is redone with the
    measured shapes at every step, so a wrong start pairing is corrected as the model
    improves), else the mass-weighted overlap with the reference shape
    O_rj = |x_r^H M x_j|^2 / (x_r^H M x_r  x_j^H M x_j) (continuity). Members of a
    near-repeated cluster share the cluster's summed score (a subspace) and are given to
    the references in ascending frequency unless the individual scores are decisive (modes
    of different families crossing). A small frequency term breaks ties.
    """
    f = state.freq_hz
    fcap = 1.6 * max(float(np.max(ref_freq, initial=0.0)),
                     float(np.max(target.f_meas, initial=0.0)) if target is not None else 0.0)
    elastic = np.nonzero((f > RIGID_HZ) & (f <= fcap))[0]
    if len(elastic) < len(ref_freq):
        elastic = np.nonzero(f > RIGID_HZ)[0]
    X = state.shapes[:, elastic]
    M = state.M
    R = np.asarray(ref_shapes)
    MX = M @ X
    num = np.abs(R.conj().T @ MX) ** 2
    nr = np.real(np.einsum("ij,ij->j", R.conj(), M @ R))
    nx = np.real(np.einsum("ij,ij->j", X.conj(), MX))
    O = num / np.outer(np.maximum(nr, 1e-300), np.maximum(nx, 1e-300))
    fref = np.asarray(ref_freq, float).copy()
    if target is not None and target.meas_shapes is not None and target.sensor_idx is not None:
        mac = _sensor_mac(X, target.sensor_idx, target.meas_shapes)
        # a model mode that does not move the sensors (an axial or torsion mode seen by
        # lateral sensors: round-off there) has no shape to compare, only noise whose MAC
        # can be high (basefit note of session 4): it scores 0 against a measured shape
        amp = np.abs(X[target.sensor_idx, :]).max(axis=0) / np.maximum(np.abs(X).max(axis=0), 1e-300)
        mac[:, amp < SILENT_ROUNDOFF] = 0.0
        has = ~np.isnan(mac[:, 0]) if mac.shape[1] else np.zeros(len(R[0]), bool)
        # only where the pairing itself found a usable shape (a mode without motion at
        # the sensors, e.g. axial with lateral sensors, has noise there, not a shape)
        if target.mac:
            has &= np.array([q is not None for q in target.mac], bool)
        # a target mode paired with such a mode is followed by continuity
        ra = np.abs(R[target.sensor_idx, :]).max(axis=0) / np.maximum(np.abs(R).max(axis=0), 1e-300)
        has &= ra >= SILENT_ROUNDOFF
        O = np.where(has[:, None], mac, O)
        fref = np.where(has, target.f_meas, fref)
    fe = f[elastic]
    cl = np.zeros(len(fe), int)
    for k in range(1, len(fe)):
        cl[k] = cl[k - 1] + (0 if (fe[k] - fe[k - 1]) < repeated_tol * fe[k] else 1)
    S = np.zeros_like(O)
    for c in np.unique(cl):
        mem = cl == c
        S[:, mem] = np.minimum(O[:, mem].sum(axis=1, keepdims=True), 1.0)   # a subspace: <= 1
    cost = -S + 0.5 * np.abs(np.log(fe[None, :] / fref[:, None]))
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(len(R[0]), int)
    out[rows] = elastic[cols]
    # within a cluster: follow the individual overlaps when they are decisive (modes of
    # different families crossing), else ascending frequency (a degenerate subspace)
    pos_of = {int(e): k for k, e in enumerate(elastic)}
    for c in np.unique(cl[cols]):
        rr = [r for r, cc in zip(rows, cols) if cl[cc] == c]
        if len(rr) < 2:
            continue
        members = sorted(pos_of[int(out[r])] for r in rr)
        sub = O[np.ix_(rr, members)]
        a_r, a_c = linear_sum_assignment(-sub)
        by_ov = {rr[i]: members[j] for i, j in zip(a_r, a_c)}
        rr_sorted = sorted(rr, key=lambda r: ref_freq[r])
        by_f = dict(zip(rr_sorted, members))
        s_ov = sum(O[r, by_ov[r]] for r in rr)
        s_f = sum(O[r, by_f[r]] for r in rr)
        pick = by_ov if s_ov > s_f + 0.2 * len(rr) else by_f
        for r in rr:
            out[r] = elastic[pick[r]]
    return out


@dataclass
class FitResult:
    """Outcome of one fit. Values in the parameters' units; std/CI of the values."""

    effect: str | None
    choice: dict
    names: list
    params: list
    theta: np.ndarray
    values: np.ndarray
    cov_theta: np.ndarray
    std: np.ndarray
    ci95: list
    identified: list
    flags: list
    chi2: float
    n: int
    k: int
    f_model: np.ndarray
    indices: np.ndarray
    state: ModalState
    model: RotorModel
    converged: bool
    n_iter: int
    loo_z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    leverage: np.ndarray = field(default_factory=lambda: np.zeros(0))   # h_ii, NaN: not fitted
    singular_values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    correlation: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    effects: list = field(default_factory=list)     # [(name, choice)] of all fitted effects

    @property
    def rel_err(self) -> np.ndarray:
        return self._rel

    def parameters_dict(self) -> dict:
        """name -> {value, std, ci95, unit, identified, note} (effect and base parameters)."""
        out = {}
        for i, (nm, p) in enumerate(zip(self.names, self.params)):
            out[nm] = {"value": float(self.values[i]), "std": float(self.std[i]),
                       "ci95": [float(self.ci95[i][0]), float(self.ci95[i][1])],
                       "unit": p.unit, "identified": bool(self.identified[i]),
                       "note": self.flags[i]}
        return out


class Problem:
    """A fit of the base tuning p plus (optionally) one effect at one discrete choice.

    ``use``: boolean mask of the target modes used in the fit (hold-out support); the
    model is evaluated and tracked for all target modes.
    """

    def __init__(self, base_model: RotorModel, target: Target, effect: Effect | None = None,
                 choice: dict | None = None, assembler: CachedAssembler | None = None,
                 use=None, start: dict | None = None, fix_base: bool = False,
                 effects: list | None = None, robust: float | None = None,
                 base_prior_std: float | None = None, parametric: bool | None = None):
        self.base_model = base_model
        self.target = target
        # effects: list of (Effect, choice); ``effect``/``choice`` is the one-item shortcut
        if effects is None:
            effects = [] if effect is None else [(effect, dict(choice or {}))]
        self.effects = [(e, dict(c or {})) for e, c in effects]
        names_e = [e.name for e, _ in self.effects]
        if len(set(names_e)) != len(names_e):
            raise ValueError(f"an effect appears twice in {names_e}")
        self.effect = self.effects[0][0] if self.effects else None
        self.choice = self.effects[0][1] if self.effects else {}
        self.asm = assembler or CachedAssembler()
        self.use = np.ones(target.n, bool) if use is None else np.asarray(use, bool)
        #: Huber constant (in standard deviations) of a robust fit; None = least squares
        self.robust = robust
        self.base = BaseTuning()
        self.base_params = [] if fix_base else self.base.params(base_model)
        if base_prior_std is not None:
            from dataclasses import replace
            self.base_params = [replace(p, prior_std=float(base_prior_std)) for p in self.base_params]
        self.eff_groups = [(e, c, e.params(base_model, c)) for e, c in self.effects]
        self.eff_params = [p for _, _, ps in self.eff_groups for p in ps]
        self.params: list[Param] = self.base_params + self.eff_params
        self.names = [p.name for p in self.params]
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"parameter names collide: {self.names}")
        self.theta_prior = np.array([p.theta_nominal for p in self.params])
        self.prior_std = np.array([p.prior_std for p in self.params])
        b = np.array([p.theta_bounds for p in self.params]).reshape(-1, 2)
        self.lo, self.hi = b[:, 0], b[:, 1]
        t0 = self.theta_prior.copy()
        sv = {}
        for e, c in self.effects:
            sv.update(e.start_values(base_model, c))
        sv = {**sv, **(start or {})}
        for i, p in enumerate(self.params):
            if p.name in sv:
                t0[i] = p.to_theta(sv[p.name])
        self.theta0 = np.clip(t0, self.lo, self.hi)
        self.refs = (target.ref_shapes, target.ref_freq)
        self._dmats = None      # cached derivative matrices (theta, list of (dM, dK, dsp))
        # parametric matrices (issue 10.4): None = not built yet, False = not available
        use_pm = PARAMETRIC if parametric is None else bool(parametric)
        self.pm = None if use_pm and all(e.parametric for e, _ in self.effects) else False
        self.n_model_builds = 0

    # ---- model and evaluation ------------------------------------------------
    def values(self, theta) -> dict:
        return {p.name: p.from_theta(t) for p, t in zip(self.params, theta)}

    def model(self, theta) -> RotorModel:
        v = self.values(theta)
        nb = len(self.base_params)
        m = self.base.apply(self.base_model, {p.name: v[p.name] for p in self.base_params}) \
            if nb else self.base_model
        copied = bool(nb)
        for eff, ch, ps in self.eff_groups:
            m = eff.apply(m, {p.name: v[p.name] for p in ps}, ch, copy=not copied)
            copied = True
        return m

    def p_of(self, v: dict) -> np.ndarray:
        if self.base_params:
            return np.array([v["p1"], v["p2"], v["p3"]], float)
        return np.asarray(self.base_model.p, float)

    def features(self, theta) -> np.ndarray:
        """[1, base tuning features, every effect's features] at ``theta``."""
        v = self.values(theta)
        p = self.p_of(v)
        out = [1.0]
        if self.base_params:
            out += self.base.features(self.base_model, v, {}, p)
        for eff, ch, ps in self.eff_groups:
            out += eff.features(self.base_model, {q.name: v[q.name] for q in ps}, ch, p)
        return np.array(out, float)

    def speed_of(self, theta) -> float:
        v = self.values(theta)
        off = speed_offset(self.base_model)
        for eff, ch, ps in self.eff_groups:
            off += eff.speed_offset({q.name: v[q.name] for q in ps})
        return float(self.target.speed_rpm + off)

    def parametric_matrices(self):
        """The :class:`ParametricMatrices` of this problem, or None (built on first use)."""
        if self.pm is None:
            try:
                self.pm = ParametricMatrices(self)
            except ValueError:
                self.pm = False
        return self.pm or None

    def speed(self, model: RotorModel) -> float:
        return float(self.target.speed_rpm + speed_offset(model))

    def evaluate(self, theta, refs=None, measured_pairing: bool = False):
        """(model, state, tracked mode indices, their frequencies) at ``theta``.

        Modes follow ``refs`` (continuity); ``measured_pairing`` pairs them by the measured
        shapes instead (used at the start and the end of a fit, not between steps, so the
        optimiser cannot profit from re-assignments).
        """
        pm = self.parametric_matrices()
        if pm is not None:
            m = None
            M, G, K = pm.matrices(theta)
            st = solve(M, G, K, self.speed_of(theta))
        else:
            m = self.model(theta)
            self.n_model_builds += 1
            M, G, K = self.asm.matrices(m)
            st = solve(M, G, K, self.speed(m))
        ref = refs or self.refs
        idx = track(st, ref[0], ref[1], target=self.target if measured_pairing else None)
        return m, st, idx, st.freq_hz[idx]

    def residuals(self, theta, f_model) -> np.ndarray:
        """Weighted residuals (data rows, Huber-transformed in a robust fit; prior rows)."""
        t = self.target
        z = ((f_model - t.f_meas) / t.sigma)[self.use]
        if self.robust is not None:
            c = self.robust
            a = np.abs(z)
            z = np.where(a <= c, z, np.sign(z) * np.sqrt(np.maximum(2.0 * c * a - c * c, 0.0)))
        pr = (np.asarray(theta) - self.theta_prior) / self.prior_std
        return np.r_[z, pr]

    def robust_weights(self, f_model) -> np.ndarray:
        """d r'/d z of the Huber transform per used data row (1 without a robust loss)."""
        t = self.target
        z = ((f_model - t.f_meas) / t.sigma)[self.use]
        if self.robust is None:
            return np.ones(len(z))
        c = self.robust
        a = np.abs(z)
        return np.where(a <= c, 1.0, c / np.sqrt(np.maximum(2.0 * c * a - c * c, 1e-300)))

    def derivative_matrices(self, theta, model: RotorModel, state: ModalState) -> list:
        """Per parameter (dM, dK, dspeed): exact from the parametric matrices, else forward
        differences of the assembled matrices."""
        pm = self.parametric_matrices()
        if pm is not None:
            return pm.derivatives(theta)
        out = []
        if model is None:
            model = self.model(theta)
        sp0 = self.speed(model)
        for j in range(len(theta)):
            th = np.array(theta, float)
            h = FD_STEP * max(1.0, abs(th[j]))
            th[j] += h
            mh = self.model(th)
            self.n_model_builds += 1
            dsp = (self.speed(mh) - sp0) / h
            if dsp != 0.0:
                out.append((None, None, dsp))
                continue
            Mh, _, Kh = self.asm.matrices(mh)
            out.append(((Mh - state.M) / h, (Kh - state.K) / h, 0.0))
        return out

    def jacobian(self, theta, model: RotorModel, state: ModalState, idx,
                 dmats: list | None = None) -> np.ndarray:
        """d f_model / d theta (n_target, k) [Hz per theta unit]; analytic eigen-derivatives
        with the derivative matrices ``dmats`` (default: fresh at ``theta``)."""
        if dmats is None:
            dmats = self.derivative_matrices(theta, model, state)
        J = np.zeros((self.target.n, len(theta)))
        for j, (dM, dK, dsp) in enumerate(dmats):
            J[:, j] = eigenvalue_derivatives(state, idx, dM, dK, dspeed_rpm=dsp)
        return J

    def _cached_dmats(self, th, m, st, exact: bool):
        """Derivative matrices, recomputed when exact or when theta moved by > DMAT_REUSE."""
        c = self._dmats
        if exact or c is None or len(c[0]) != len(th) or np.max(np.abs(th - c[0]), initial=0) > DMAT_REUSE:
            self._dmats = (np.array(th, float), self.derivative_matrices(th, m, st))
        return self._dmats[1]

    # ---- Levenberg-Marquardt -------------------------------------------------
    def fit(self, max_iter: int = 40, tol: float = 1e-9, theta0=None, repair_rounds: int = 1) -> FitResult:
        """LM fit from ``theta0``; modes paired by the measured shapes at the start and
        re-checked at the end (refit, up to ``repair_rounds`` times, if that changed)."""
        th = np.clip(np.array(self.theta0 if theta0 is None else theta0, float), self.lo, self.hi)
        res = self._fit(th, max_iter, tol)
        for _ in range(repair_rounds if self.target.meas_shapes is not None else 0):
            _, st, idx, _ = self.evaluate(res.theta, refs=(res.state.shapes[:, res.indices],
                                                           res.state.freq_hz[res.indices]),
                                          measured_pairing=True)
            if np.array_equal(idx, res.indices):
                break
            r2 = self._fit(res.theta, max_iter, tol)
            if r2.chi2 >= res.chi2:
                break
            res = r2
        return res

    def _fit(self, th, max_iter, tol) -> FitResult:
        m, st, idx, fm = self.evaluate(th, measured_pairing=True)
        refs = (st.shapes[:, idx], st.freq_hz[idx])
        r = self.residuals(th, fm)
        cost = float(r @ r)
        mu = 1e-3
        converged = False
        it = 0
        sig = self.target.sigma
        exact = False
        for it in range(1, max_iter + 1):
            J = self.jacobian(th, m, st, idx, self._cached_dmats(th, m, st, exact))
            w = self.robust_weights(fm)
            Jw = np.r_[(J / sig[:, None])[self.use] * w[:, None], np.diag(1.0 / self.prior_std)]
            A = Jw.T @ Jw
            g = Jw.T @ r
            improved = False
            step = np.zeros(len(th))
            for trial in range(12):
                D = np.diag(np.maximum(np.diag(A), 1e-12))
                try:
                    step = -np.linalg.solve(A + mu * D, g)
                except np.linalg.LinAlgError:
                    mu *= 10
                    continue
                if trial == 0:
                    # decrease predicted by the linear model: negligible -> converged
                    pred = -(2.0 * g @ step + step @ A @ step)
                    if pred < PRED_TOL * max(cost, 1.0):
                        break
                tn = np.clip(th + step, self.lo, self.hi)
                mn, stn, idxn, fmn = self.evaluate(tn, refs)
                rn = self.residuals(tn, fmn)
                cn = float(rn @ rn)
                if cn < cost:
                    rel = (cost - cn) / max(cost, 1e-300)
                    th, m, st, idx, fm, r = tn, mn, stn, idxn, fmn, rn
                    refs = (st.shapes[:, idx], st.freq_hz[idx])
                    cost = cn
                    mu = max(mu / 5.0, 1e-9)
                    improved = True
                    break
                mu *= 5.0
            done = (not improved) or rel < tol or np.max(np.abs(step)) < 1e-7
            if done:
                c = self._dmats
                stale = c is None or not np.array_equal(c[0], th)
                if stale and not exact and len(th):
                    # converged with reused derivative matrices: one more look with exact ones
                    exact = True
                    mu = 1e-3
                    continue
                converged = True
                break
            exact = False
        c = self._dmats
        fresh = c is not None and len(c[0]) == len(th) and np.array_equal(c[0], th)
        J = self.jacobian(th, m, st, idx, c[1] if fresh else None)
        return self._result(th, m, st, idx, fm, J, converged, it)

    def _result(self, th, m, st, idx, fm, J, converged, n_iter) -> FitResult:
        t = self.target
        if m is None:
            m = self.model(th)
        z = ((fm - t.f_meas) / t.sigma)[self.use]
        chi2 = float(z @ z)
        n = int(self.use.sum())
        k = len(th)
        Jw = (J / t.sigma[:, None])[self.use]
        F = Jw.T @ Jw + np.diag(1.0 / self.prior_std ** 2)
        s2 = max(1.0, chi2 / max(n - k, 1))
        try:
            cov = np.linalg.inv(F) * s2
        except np.linalg.LinAlgError:
            cov = np.linalg.pinv(F) * s2
        sd_t = np.sqrt(np.maximum(np.diag(cov), 0.0))
        vals = np.array([p.from_theta(x) for p, x in zip(self.params, th)])
        std, ci = [], []
        for p, x, s in zip(self.params, th, sd_t):
            if p.log:
                std.append(p.from_theta(x) * s)
            else:
                std.append(p.scale * s)
            ci.append((p.from_theta(max(x - 1.96 * s, p.theta_bounds[0])),
                       p.from_theta(min(x + 1.96 * s, p.theta_bounds[1]))))
        ident, flags, sv, corr = identifiability(Jw, self.prior_std, cov, self.names)
        for j in range(k):   # a value pinned at a bound is not an identified value
            if (th[j] <= self.lo[j] + 1e-9 * max(1.0, abs(self.lo[j]))
                    or th[j] >= self.hi[j] - 1e-9 * max(1.0, abs(self.hi[j]))):
                ident[j] = False
                flags[j] = ("at its bound; " + flags[j]) if flags[j] != "identified" else "at its bound"
        # leave-one-out prediction errors (linearised, PRESS): z_i / (1 - h_ii), with the
        # leverages h of the regularised least-squares fit; NaN for modes not in the fit
        loo, lev = np.full(t.n, np.nan), np.full(t.n, np.nan)
        try:
            Finv = np.linalg.inv(F)
            h = np.einsum("ij,jk,ik->i", Jw, Finv, Jw)
            loo[self.use] = z / np.maximum(1.0 - h, 1e-6)
            lev[self.use] = h
        except np.linalg.LinAlgError:
            pass
        res = FitResult(effect=self.effect.name if self.effect else None, choice=self.choice,
                        effects=[(e.name, dict(c)) for e, c in self.effects],
                        names=self.names, params=self.params, theta=th, values=vals, cov_theta=cov,
                        std=np.array(std), ci95=ci, identified=ident, flags=flags, chi2=chi2, n=n,
                        k=k, f_model=fm, indices=idx, state=st, model=m, converged=converged,
                        n_iter=n_iter, loo_z=loo, leverage=lev, singular_values=sv, correlation=corr)
        res._rel = (fm - t.f_meas) / t.f_meas
        return res


class ParametricMatrices:
    """M, G, K of a :class:`Problem` as sum_k phi_k(theta) A_k (issue 10.4).

    phi = :meth:`Problem.features` (1, the tuning p's features, every effect's features);
    the A_k are solved once from exact assemblies at ``n_features`` sample points and the
    decomposition is verified at one more point (relative error < ``PM_TOL`` of M and K,
    else ValueError and the problem falls back to model copies). A fit step then costs
    one weighted sum and one eigen-solve; derivative matrices are sum_k dphi_k/dtheta A_k.
    """

    def __init__(self, pb: "Problem", seed: int = 20261215):
        self.pb = pb
        rng = np.random.default_rng(seed)
        F = len(pb.features(pb.theta0))
        pts = [pb.theta0] + [self._sample(rng) for _ in range(F)]
        Phi = np.array([pb.features(t) for t in pts])
        Y = []
        for t in pts:
            M, G, K = pb.asm.matrices(pb.model(t))
            pb.n_model_builds += 1
            Y.append(np.concatenate([M.ravel(), G.ravel(), K.ravel()]))
        Y = np.array(Y)
        chk = F
        try:
            if np.linalg.cond(Phi[:F]) > 1e10:
                raise ValueError("feature samples are degenerate")
            A = np.linalg.solve(Phi[:F], Y[:F])
        except np.linalg.LinAlgError:
            raise ValueError("feature samples are degenerate") from None
        n = pb.base_model.n_dof
        nn = n * n
        # entries of the parameter parts below round-off are exactly zero (keeps the
        # derivative matrices local, so the eigen-derivatives work on a few DOFs)
        phimax = np.maximum(np.abs(Phi[:F]).max(axis=0), 1e-300)
        for a in range(3):
            blk = slice(a * nn, (a + 1) * nn)
            scale = np.abs(Y[:, blk]).max(initial=0.0)
            for k in range(1, F):
                row = A[k, blk]
                row[np.abs(row) * phimax[k] < 1e-12 * scale] = 0.0
        rec = Phi[chk] @ A
        for a, b in ((0, nn), (2 * nn, 3 * nn)):
            ref = np.linalg.norm(Y[chk, a:b])
            if np.linalg.norm(rec[a:b] - Y[chk, a:b]) > PM_TOL * max(ref, 1e-300):
                raise ValueError("the model is not linear in the declared features")
        self.n = n
        self.A = A.reshape(F, 3, n, n)

    def _sample(self, rng) -> np.ndarray:
        pb = self.pb
        lo = np.maximum(pb.lo, pb.theta_prior - 1.0)
        hi = np.minimum(pb.hi, pb.theta_prior + 1.0)
        return lo + (hi - lo) * rng.uniform(0.1, 0.9, len(lo))

    def matrices(self, theta):
        phi = self.pb.features(theta)
        S = np.tensordot(phi, self.A, axes=1)
        M, G, K = S[0], S[1], S[2]
        return 0.5 * (M + M.T), G, 0.5 * (K + K.T)

    def derivatives(self, theta) -> list:
        out = []
        pb = self.pb
        sp0 = pb.speed_of(theta)
        for j in range(len(theta)):
            h = 1e-6 * max(1.0, abs(theta[j]))
            tp = np.array(theta, float); tp[j] += h
            tm = np.array(theta, float); tm[j] -= h
            dphi = (pb.features(tp) - pb.features(tm)) / (2.0 * h)
            dsp = (pb.speed_of(tp) - sp0) / h
            if dsp != 0.0:
                out.append((None, None, dsp))
                continue
            D = np.tensordot(dphi, self.A, axes=1)
            dM, dK = 0.5 * (D[0] + D[0].T), 0.5 * (D[2] + D[2].T)
            out.append((dM, dK, 0.0))
        return out


def identifiability(Jw: np.ndarray, prior_std: np.ndarray, cov: np.ndarray, names: list):
    """(identified flags, notes, singular values, correlation matrix); see module docstring."""
    k = Jw.shape[1]
    if k == 0:
        return [], [], np.zeros(0), np.zeros((0, 0))
    Js = Jw * prior_std[None, :]
    _, s, Vt = np.linalg.svd(Js, full_matrices=True) if Js.shape[0] else (None, np.zeros(0), np.eye(k))
    s_full = np.zeros(k)
    s_full[:len(s)] = s
    smax = max(s_full.max(initial=0.0), 1e-300)
    weak = [i for i in range(k) if s_full[i] < 1.0 or s_full[i] < 1e-6 * smax]
    sd = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    corr = cov / np.outer(sd, sd)
    ident, flags = [], []
    for j in range(k):
        notes = []
        if any(abs(Vt[i, j]) > 0.5 for i in weak):
            notes.append("unidentifiable (small singular value of the sensitivity matrix)")
        if sd[j] > 0.5 * prior_std[j]:
            notes.append("data barely constrain it (posterior std > half the prior std)")
        partners = [names[i] for i in range(k) if i != j and abs(corr[i, j]) > CORR_MAX]
        if partners:
            notes.append("collinear with " + ", ".join(partners) + f" (|corr| > {CORR_MAX})")
        ident.append(not notes)
        flags.append("; ".join(notes) if notes else "identified")
    return ident, flags, s_full, corr
