"""Is a broken-bar group's position in the data? The generator's own physics decides.

For a case with a broken-bar group, :func:`position_distance` computes the smallest chi2
distance between the measured quantities the case wrote (the modes written, with the true
frequency sigma; the shapes at the sensors with the case's shape noise when it wrote shapes)
of the true system and those of the same system with the same group (same side, size and
per-bar scales) started at another bar, over every start whose group centre lies more than
one bar from every frequency-identical image of the true centre (beta, -beta, beta + pi,
pi - beta). Noise free: the distance is what separates the true position from the nearest
wrong one, in chi2 units of the generator's noise.

* frequencies: z_k = (f_alt - f_true) / sigma_k over the written modes; a peak the case
  merged from two modes is the mean of the same two modes at the other position;
* shapes: per written mode the true shape at the sensors T (scaled to unit maximum, real
  at standstill) against the other position's S with the best complex factor a,
  (T - a S) / shape_noise, real and imaginary parts (real only at standstill);
* the measured modes are paired anew at the other position (Hungarian assignment on the
  summed cost, as the loop re-pairs per position); merged peaks keep their two modes;
* tuning against p: the loop refits p (3 factors) and the bars lost; at the other
  positions with the smallest cost linearised at the true position, one or two Gauss-Newton
  steps of (log p, log loss) are taken from the true values and the cost is evaluated at
  the step. Every value reported is a chi2 a refit actually reaches (no linear estimate):
  the distance is an upper bound of the fully refitted one, so it errs towards calling a
  position identifiable (the strict grade then applies).

Everything here uses ``physics`` and ``generator.build_truth`` only (never the package).
"""
from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from . import generator as gen
from . import physics as ph

VERSION = 1                 # bump when the distance changes (invalidates cached values)
N_REFIT = 3                 # other positions refitted (the best by the linearised cost)
GN_STEPS = 2
D_THETA = 1e-3              # finite-difference step of log p and log(bars lost)


def _images(c: float, count: int) -> list[float]:
    return [c, -c, c + count / 2.0, -c + count / 2.0]


def _circ(d: float, n: int) -> float:
    d = d % n
    return min(d, n - d)


class _Case:
    """The written quantities of a case and the cost of any system against them."""

    def __init__(self, model, truth: dict):
        self.model, self.truth = model, truth
        self.eff = next(e for e in truth["effects"] if e["name"] == "broken_bars")
        self.others = [e for e in truth["effects"] if e is not self.eff]
        self.speed = gen.actual_speed(truth)
        self.count = model.end_bars.count
        f, X = ph.solve(gen.build_truth(model, truth), self.speed)
        band = f <= truth["f_max"]
        f, X = f[band], X[:, band]
        self.n_band = int(band.sum())
        idx = self._written_indices(truth, f)
        self.idx = idx
        merged = {int(i): int(j) for i, j in truth.get("merged_modes") or []}
        self.merged = merged
        self.sig = np.array([m["sigma_hz"] for m in truth["modes"]], float)
        self.f_t = np.array([0.5 * (f[i] + f[merged[i]]) if i in merged else f[i] for i in idx])
        self.shapes = bool(truth["with_shapes"])
        self.at_speed = self.speed != 0.0
        if self.shapes:
            rows = [ph.dof(n, gen.DOF_NAMES.index(d)) for n, d in truth["sensors"]]
            self.rows = np.array(rows)
            T = X[np.ix_(self.rows, idx)]
            T = T / np.abs(T).max(axis=0)
            self.T = T if self.at_speed else T.real.astype(complex)
            self.s_noise = float(truth["shape_noise"])

    @staticmethod
    def _written_indices(truth, f):
        """The written modes' indices into the in-band modes: the truth's model_index when
        recorded, else by the noise-free frequencies (f_true) in order."""
        if truth.get("model_index"):
            return [int(i) for i in truth["model_index"]]
        merged = {int(i): int(j) for i, j in truth.get("merged_modes") or []}
        out, j = [], 0
        for m in truth["modes"]:
            ft = m["f_true"]
            best = None
            for i in range(j, len(f)):
                v = 0.5 * (f[i] + f[merged[i]]) if i in merged else f[i]
                if abs(v / ft - 1.0) < 1e-7:
                    best = i
                    break
            if best is None:
                raise ValueError(f"case {truth['case']}: written mode at {ft:.4f} Hz not found "
                                 "in the re-solved truth")
            out.append(best)
            j = best + 1
        return out

    def effects_at(self, start: int, theta=None) -> tuple[list, list]:
        """(effects, p) with the group started at bar ``start`` (1-based) and theta =
        (log p factors x3, log loss factor) applied."""
        e = copy.deepcopy(self.eff)
        n = len(e["bars"])
        e["bars"] = [(start - 1 + j) % self.count + 1 for j in range(n)]
        p = np.array(self.truth["p_true"], float)
        if theta is not None:
            p = p * np.exp(theta[:3])
            g = float(np.exp(theta[3]))
            e["scales"] = [float(np.clip(1.0 - (1.0 - s) * g, 0.0, 1.0)) for s in e["scales"]]
        return [e] + self.others, list(p)

    def modes(self, start: int, theta=None):
        effs, p = self.effects_at(start, theta)
        f, X = ph.solve(gen.build_truth(self.model, self.truth, effects=effs, p=p), self.speed)
        band = f <= self.truth["f_max"] * 1.05
        return f[band], X[:, band]

    def _pair_costs(self, f, X):
        """cost[k, j] of written mode k against mode j, and the residual vectors."""
        z = (f[None, :] - self.f_t[:, None]) / self.sig[:, None]
        cost = z ** 2
        res = None
        if self.shapes:
            S = X[self.rows]
            if not self.at_speed:
                S = S.real.astype(complex)
            num = self.T.conj().T @ S                              # k x j: T_k^H S_j
            ss = np.maximum(np.einsum("ij,ij->j", S.conj(), S).real, 1e-300)
            a = np.conj(num) / ss[None, :]                         # a_kj = S_j^H T_k / |S_j|^2
            tt = np.einsum("ij,ij->j", self.T.conj(), self.T).real
            cost = cost + (tt[:, None] - np.abs(num) ** 2 / ss[None, :]) / self.s_noise ** 2
            res = a
        return z, cost, res

    def residual(self, f, X, pairing=None):
        """(chi2, residual vector, pairing) of the modes (f, X) against the written ones."""
        z, cost, a = self._pair_costs(f, X)
        nk = len(self.idx)
        if pairing is None:
            pairing = np.full(nk, -1)
            fixed = [k for k, i in enumerate(self.idx) if i in self.merged]
            free = [k for k in range(nk) if k not in fixed]
            used = set()
            for k in fixed:
                pairing[k] = self.idx[k]
                used |= {self.idx[k], self.merged[self.idx[k]]}
            cols = [j for j in range(len(f)) if j not in used]
            if free:
                C = cost[np.ix_(free, cols)]
                r, c = linear_sum_assignment(C)
                for rr, cc in zip(r, c):
                    pairing[free[rr]] = cols[cc]
        vec = []
        for k in range(nk):
            j = pairing[k]
            if self.idx[k] in self.merged:
                i2 = self.merged[self.idx[k]]
                vec.append((0.5 * (f[j] + f[i2]) - self.f_t[k]) / self.sig[k])
            else:
                vec.append(z[k, j])
        vec = [np.array(vec)]
        if self.shapes:
            S = X[self.rows][:, pairing]
            if not self.at_speed:
                S = S.real.astype(complex)
            aa = a[np.arange(nk), pairing]
            R = (self.T - S * aa[None, :]) / self.s_noise
            vec.append(R.real.ravel())
            if self.at_speed:
                vec.append(R.imag.ravel())
        v = np.concatenate(vec)
        return float(v @ v), v, pairing


def _start_of(c0: float, n: int) -> int:
    return int(round(c0 - (n - 1) / 2.0)) + 1


def position_distance(model, truth: dict) -> dict:
    """The identifiability record of a broken-bar case (see the module docstring):
    distance (refitted chi2 to the nearest wrong position), distance_unprojected (same
    p and loss), start (1-based) of that position, n_other (positions compared), and
    check_true (chi2 of the true position against itself: 0 up to round-off)."""
    cs = _Case(model, truth)
    n = len(cs.eff["bars"])
    c_t = (cs.eff["bars"][0] - 1) + (n - 1) / 2.0
    imgs = _images(c_t, cs.count)
    starts = [s for s in range(1, cs.count + 1)
              if min(_circ((s - 1) + (n - 1) / 2.0 - x, cs.count) for x in imgs) > 1.0]
    f0, X0 = cs.modes(cs.eff["bars"][0])
    chk, v0, pair0 = cs.residual(f0, X0)
    # sensitivities at the true position (for the linearised ranking)
    J = []
    for k in range(4):
        th = np.zeros(4)
        th[k] = D_THETA if k < 3 else -D_THETA
        fk, Xk = cs.modes(cs.eff["bars"][0], th)
        J.append((cs.residual(fk, Xk, pair0)[1] - v0) / th[k])
    J = np.column_stack(J)
    Q = np.linalg.qr(J)[0]
    unproj, lin = {}, {}
    for s in starts:
        f, X = cs.modes(s)
        c2, v, _ = cs.residual(f, X)
        unproj[s] = c2
        vp = v - Q @ (Q.T @ v)
        lin[s] = float(vp @ vp)
    best = dict(unproj)
    for s in sorted(starts, key=lambda x: lin[x])[:N_REFIT]:
        th = np.zeros(4)
        for _ in range(GN_STEPS):
            f, X = cs.modes(s, th)
            c2, v, pr = cs.residual(f, X)
            best[s] = min(best[s], c2)
            Js = []
            for k in range(4):
                d = np.zeros(4)
                d[k] = D_THETA if k < 3 else -D_THETA
                fk, Xk = cs.modes(s, th + d)
                Js.append((cs.residual(fk, Xk, pr)[1] - v) / d[k])
            step = np.linalg.lstsq(np.column_stack(Js), -v, rcond=None)[0]
            th = th + np.clip(step, -0.3, 0.3)
        f, X = cs.modes(s, th)
        best[s] = min(best[s], cs.residual(f, X)[0])
    s_min = min(best, key=lambda x: best[x])
    return {"distance": float(best[s_min]), "distance_unprojected": float(min(unproj.values())),
            "start": int(s_min), "n_other": len(starts), "check_true": float(chk),
            "with_shapes": cs.shapes, "version": VERSION}


def _key(truth: dict) -> str:
    keep = {k: truth.get(k) for k in ("effects", "p_true", "declared_speed_rpm", "sensors",
                                      "with_shapes", "shape_noise", "f_max", "modes",
                                      "merged_modes", "dropped_modes")}
    keep["version"] = VERSION
    return hashlib.sha1(json.dumps(keep, sort_keys=True, default=str).encode()).hexdigest()[:16]


def cached_position_distance(model, truth: dict, cache_dir: Path | None = None) -> dict:
    """:func:`position_distance`, stored in ``cache_dir`` (default: the work dir's
    ``grading_cache`` beside ``cases/``, when the case folder still exists)."""
    if cache_dir is None and truth.get("folder"):
        folder = Path(truth["folder"])
        if folder.parent.name == "cases" and folder.parent.is_dir():
            cache_dir = folder.parent.parent / "grading_cache"
    key = _key(truth)
    path = None
    if cache_dir is not None:
        path = Path(cache_dir) / f"position_{int(truth['case']):04d}_{key}.json"
        if path.is_file():
            try:
                return json.loads(path.read_text())
            except json.JSONDecodeError:
                pass
    out = position_distance(model, truth)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(out))
        except OSError:
            pass
    return out
