"""Where on the cage a broken-bar group is: a scan of every position (issue 9, item 2).

A fitted ``broken_bars`` candidate (side, group size n, bars lost b and the tuning p) is
moved over every start bar of its side (of half of it for frequencies only: a half turn
maps the rotor onto itself), at its group size and one neighbouring size, with b and p
kept: the bars' stiffness is linear in
their scales, so the model's K at any position is the intact K minus (b / n) times the
group's bar matrices (12x12 blocks of :func:`exudyn_rotor.assembly.end_bars.bar_contributions`),
and one eigen-solution per position gives, after pairing the measured modes anew at that
position (Hungarian assignment on the cost below, each measured mode within ``WINDOW`` model
modes of the fit's pair, a mode that fits nowhere costs ``Z_UNPAIRED``^2: the fit's pairs were
made at another position, or by the base fit without the fault, and one wrong pair there
would decide the position),

* the frequency chi-square ((f_i - f_i^meas) / sigma_i)^2 of each measured mode, and,
  where the data carry shapes,
* the shape chi-square |m_i - a_i x_i|^2 / s^2 - dof_i of the measured shape m_i (scaled to a
  largest component of one) against the model shape x_i at the sensors (a_i the
  least-squares modal scale); s^2 the shape noise per real number, estimated robustly at the
  best position (median over the paired modes of residual / median of chi2(dof_i)), so that
  a few wrong pairs or position-sensitive modes do not inflate it. A measured pair closer
  than ``DEGENERATE_REL`` (or 3 sigma) is compared with a 2-D model subspace (the model mode
  and a neighbour): the orientation of a nearly repeated pair is set by tiny model details and
  by the noise, not by the bars.

The frequencies of the cage cannot tell a group at angle beta from its images -beta,
beta + pi, pi - beta (the bearings are orthotropic along y and z only), so every position
is folded into the fundamental domain d in [0, count / 4] (group centre, bars). The
positions whose total cost is within ``DCHI2_SET`` of the best form the set of equally good
positions; the claimed position is the centre of the contiguous run of that set (in d) that
holds the best one, at the image the shapes prefer. Unless that run is the only one and
every centre in it lies within ``POSITION_TOL`` of the claim, the data do not determine
the position, and the note says so; the note states the half width of the run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2 as chi2_dist

from ..assembly.end_bars import bar_contributions
from ..model.schema import RotorModel
from .pairing import Z_UNPAIRED
from .sensitivity import CachedAssembler, solve

#: chi-square margin of the set of equally good positions (2 sigma of one parameter)
DCHI2_SET = 4.0
#: the position counts as determined when every equally good centre (2 sigma) lies within
#: this many bars of the claimed one (one contiguous run at most twice as wide)
POSITION_TOL = 2.5
#: measured pairs closer than this (relative, or 3 sigma) are compared as 2-D subspaces
DEGENERATE_REL = 1e-3
#: model modes around the fit's pair of a measured mode that the scan may pair it with
WINDOW = 2


@dataclass
class PositionScan:
    """Cost of a fitted bar group at every start bar of its side.

    n_bars, starts: group size and 1-based start bar of each scanned group; centre: group centre (0-based bars); folded: the centre in
    the fundamental domain [0, count/4]; chi2_freq, chi2_shape, cost = their sum; best:
    index of the lowest cost; in_set: cost <= best + DCHI2_SET; runs: the (lo, hi) folded
    runs of equally good centres (0-based bars), run: the one holding the best; chosen: index of the claimed start; determined: False when the
    equally good centres are not all within ``POSITION_TOL`` of the claim; shape_sigma: the estimated shape noise (None without shapes).
    """

    side: str
    n_bars: np.ndarray
    bars_lost: float
    count: int
    offset: float
    starts: np.ndarray
    centre: np.ndarray
    folded: np.ndarray
    chi2_freq: np.ndarray
    chi2_shape: np.ndarray
    cost: np.ndarray
    best: int
    in_set: np.ndarray
    run: tuple
    runs: list
    chosen: int
    determined: bool
    shape_sigma: float | None
    #: a sentence appended to :meth:`sentence` (broken_bars.place: tuning held at its prior)
    caveat: str | None = None

    @property
    def chosen_bar(self) -> int:
        return int(self.starts[self.chosen])

    @property
    def chosen_n(self) -> int:
        return int(self.n_bars[self.chosen])

    def sentence(self) -> str:
        """One plain sentence on what the data say about the position."""
        s = self._sentence()
        return f"{s}; {self.caveat}" if self.caveat else s

    def _sentence(self) -> str:
        n = self.chosen_n
        c = self.centre[self.chosen] + 1.0
        what = "frequencies and shapes" if self.shape_sigma is not None else "frequencies"
        images = ", ".join(f"{x:g}" for x in image_centres(c - 1.0, self.count, self.offset) + 1.0)
        runs = " or ".join(f"{a + 1:g}..{b + 1:g}" if b > a else f"{a + 1:g}" for a, b in self.runs)
        dom = f"1..{self.count / 4.0 + 1:g}"
        if not self.determined:
            return (f"broken-bar position not determined to within {POSITION_TOL:g} bars by the "
                    f"{what}: the group centres within "
                    f"chi2 + {DCHI2_SET:g} of the best lie at folded centre bars {runs} (of {dom}; "
                    f"cost range {np.ptp(self.cost):.1f}); side {self.side} and bars lost are fitted, "
                    f"the claimed centre bar {c:g} ({n} bars from bar {self.chosen_bar}) is only the "
                    f"middle of the equally good positions around the best")
        w = 0.5 * (self.run[1] - self.run[0])
        return (f"broken-bar group centre at bar {c:g} +- {w:g} ({n} bars from bar {self.chosen_bar}, "
                f"{self.side} side; equally good from the {what}: folded centre bars {runs} of "
                f"{dom}; frequency-identical images at centre bars {images})")


def image_centres(c: float, count: int, offset: float = 0.0) -> np.ndarray:
    """Group centre c (0-based bars) and its frequency-identical images (angles -beta,
    beta + pi, pi - beta; bar i at angle offset + 2 pi i / count), as centres mod count."""
    h = count / 2.0
    o = offset * count / np.pi          # the image -beta of bar c is bar -c - o
    return np.array(sorted({round(x % count, 6) for x in (c, -c - o, c + h, h - c - o)}))


def fold(c, count: int, offset: float = 0.0):
    """Group centre(s) c (0-based bars) folded into the fundamental domain [0, count/4]
    of the images (in bars from the +y axis, with the bars' ``offset`` angle [rad])."""
    h = count / 2.0
    x = np.mod(np.asarray(c, float) + 0.5 * offset * count / np.pi, h)
    return np.minimum(x, h - x)


def side_blocks(model: RotorModel, side: str):
    """(packet node, ring node, (count, 12, 12)): each bar's K on ``side`` at model.p."""
    Ks = [c for c in bar_contributions(model) if c.label.startswith(f"{side} end bar ")]
    return Ks[0].nodes, np.array([c.K for c in Ks]), Ks[0].dofs


def degenerate_partner(f_meas, sigma, rel: float = DEGENERATE_REL) -> dict:
    """Target mode -> the other member of its near-repeated measured pair (the nearest mode
    measured within max(rel, 3 sigma)): the orientation of such a pair's shapes is set by tiny
    model details and by the noise, so only its 2-D subspace is compared."""
    out = {}
    for a in range(len(f_meas)):
        for b in range(len(f_meas)):
            d = abs(f_meas[b] - f_meas[a])
            if a != b and d < max(rel * f_meas[a], 3.0 * max(sigma[a], sigma[b])):
                if a not in out or d < abs(f_meas[out[a]] - f_meas[a]):
                    out[a] = b
    return out


def _measured_shapes(target) -> list:
    """Per target mode: (valid-sensor mask, shape scaled to a largest component of 1, real
    numbers per component: 1 real, 2 complex), or None without a shape (< 3 sensors)."""
    out = [None] * target.n
    if target.meas_shapes is None or target.sensor_idx is None:
        return out
    for i in range(target.n):
        m = target.meas_shapes[:, i]
        v = ~np.isnan(m)
        if v.sum() < 3 or not np.any(m[v]):
            continue
        mm = m[v] / np.max(np.abs(m[v]))
        out[i] = (v, mm, 2 if np.any(np.abs(np.imag(mm)) > 0) else 1)
    return out


def shape_residuals(X: np.ndarray, window, meas: list, partner: dict) -> tuple:
    """(R, dof): R[i, c] the residual sum of squares of measured shape i after its
    least-squares fit by model mode ``window[c]`` at the sensors (X: n_sensors x n_modes), or,
    for a measured near-repeated pair (``partner``), by the better 2-D subspace of that mode
    and a neighbour; dof[i] its real degrees of freedom. NaN rows: no shape."""
    window = np.asarray(window, int)
    R = np.full((len(meas), len(window)), np.nan)
    dof = np.full(len(meas), np.nan)
    for i, ms in enumerate(meas):
        if ms is None:
            continue
        v, mm, w = ms
        Xv = X[v]
        g = Xv.conj().T @ mm                               # x_j^H m
        nx = np.maximum(np.sum(np.abs(Xv) ** 2, axis=0), 1e-300)
        m2 = float(np.real(np.vdot(mm, mm)))
        if i not in partner:
            dof[i] = w * (v.sum() - 1)
            R[i] = m2 - np.abs(g[window]) ** 2 / nx[window]
            continue
        dof[i] = w * (v.sum() - 2)
        best = np.full(len(window), np.inf)
        for sh in (-1, 1):                                 # span(x_j, x_{j+sh})
            k = window + sh
            ok = (k >= 0) & (k < X.shape[1])
            j, k = window[ok], k[ok]
            b = np.einsum("si,si->i", Xv[:, j].conj(), Xv[:, k])
            det = np.maximum(nx[j] * nx[k] - np.abs(b) ** 2, 1e-300)
            q = (nx[k] * np.abs(g[j]) ** 2 + nx[j] * np.abs(g[k]) ** 2
                 - 2.0 * np.real(np.conj(g[j]) * b * g[k])) / det
            best[ok] = np.minimum(best[ok], m2 - q)
        R[i] = best
    return np.maximum(R, 0.0), dof


def assign(C: np.ndarray, cap: float) -> np.ndarray:
    """The model column of each row (measured mode) for the least total cost, every row
    either paired or unpaired at cost ``cap`` (-1); each column used once."""
    n, m = C.shape
    big = 1e3 * cap + 1e9
    full = np.full((n, m + n), big)
    full[:, :m] = np.where(np.isfinite(C), np.minimum(C, big), big)
    full[np.arange(n), m + np.arange(n)] = cap
    rows, cols = linear_sum_assignment(full)
    out = np.full(n, -1)
    out[rows] = np.where(cols < m, cols, -1)
    return out


def _solve_positions(M, G, K0, Kb, dofs, combos, bars_lost, speed_rpm, sensor_idx):
    """Model frequencies (and shapes at the sensors, or None) with each (n, start) group."""
    count = len(Kb)
    ix = np.ix_(dofs, dofs)
    F, X = [], []
    for n, s in combos:
        group = [(s - 1 + j) % count for j in range(n)]
        K = K0.copy()
        K[ix] -= (float(bars_lost) / n) * Kb[group].sum(axis=0)
        st = solve(M, G, 0.5 * (K + K.T), speed_rpm)
        F.append(st.freq_hz)
        X.append(None if sensor_idx is None else st.shapes[np.asarray(sensor_idx), :])
    return F, X


def _noise_of(R, dof, a) -> float | None:
    """Shape noise variance (per real number) from the paired modes' residuals: the median of
    R / median(chi2(dof)), robust against a few wrong pairs and position-sensitive modes."""
    r = [R[i, c] / chi2_dist.median(dof[i]) for i, c in enumerate(a)
         if c >= 0 and np.isfinite(R[i, c]) and dof[i] >= 1]
    return max(float(np.median(r)), 1e-12) if r else None


def group_sizes(bars_lost: float, n_fit: int, largest: int = 4) -> list[int]:
    """The fitted group size and one neighbour that can lose ``bars_lost`` bars (n >=
    bars_lost, 1..``largest``): together their centres fall on whole and half bars."""
    lo = max(1, int(np.ceil(float(bars_lost) - 1e-9)))
    n_fit = int(min(max(n_fit, lo), largest))
    nb = [m for m in (n_fit + 1, n_fit - 1) if lo <= m <= largest]
    return [n_fit] + nb[:1]


def scan_positions(model: RotorModel, target, side: str, n_bars, bars_lost: float,
                   p, indices, speed_rpm: float, asm: CachedAssembler | None = None,
                   use=None) -> PositionScan:
    """Every start bar of ``side`` and every group size in ``n_bars`` (an int or a list) for a
    group losing ``bars_lost`` bars, at the tuning ``p``; ``indices``: the model mode paired
    with each target mode by the fit. At every position the measured modes are paired anew
    (frequency and shape, within ``WINDOW`` model modes of the fit's pairs, a mode that fits
    nowhere costs ``Z_UNPAIRED``^2): a pair made at another position (or by the base fit
    without the fault) must not decide the position."""
    asm = asm or CachedAssembler()
    sizes = [int(n_bars)] if np.isscalar(n_bars) else [int(n) for n in n_bars]
    m = model.copy()
    m.p = np.asarray(p, float)
    M, G, K0 = asm.matrices(m)
    _, Kb, dofs = side_blocks(m, side)
    count = len(Kb)
    use = np.ones(target.n, bool) if use is None else np.asarray(use, bool)
    rows = np.flatnonzero(use)
    idx = np.asarray(indices, int)[rows]
    meas = [x for i, x in enumerate(_measured_shapes(target)) if use[i]]
    f_meas, sigma = target.f_meas[rows], target.sigma[rows]
    partner = degenerate_partner(f_meas, sigma)
    # frequencies only: a half turn (the rotor's frequencies repeat at beta + pi); measured
    # shapes can tell beta from -beta (and from beta + pi where modes couple axial or torsion
    # motion with lateral motion): every bar
    shapes = any(x is not None for x in meas)
    last = count if shapes else (count + 1) // 2
    combos = [(n, s) for n in sizes for s in range(1, last + 1)]
    F, X = _solve_positions(M, G, K0, Kb, dofs, combos, bars_lost, speed_rpm,
                            target.sensor_idx if shapes else None)
    n_modes = min(len(f) for f in F)
    window = np.arange(max(int(idx.min()) - WINDOW, 0), min(int(idx.max()) + WINDOW + 1, n_modes))
    far = np.abs(window[None, :] - idx[:, None]) > WINDOW
    Zf = []
    for f in F:
        z2 = ((f[window][None, :] - f_meas[:, None]) / sigma[:, None]) ** 2
        z2[far] = np.inf
        Zf.append(z2)
    cap = Z_UNPAIRED ** 2
    A = [assign(z2, cap) for z2 in Zf]
    cost = np.array([_total(z2, a, cap) for z2, a in zip(Zf, A)])
    cf, sig = cost.copy(), None
    if shapes:
        RD = [shape_residuals(x, window, meas, partner) for x in X]
        for _ in range(3):          # noise at the best position <-> best position
            kb = int(np.argmin(cost))
            s2 = _noise_of(RD[kb][0], RD[kb][1], A[kb])
            if s2 is None:
                break
            sig = float(np.sqrt(s2))
            C = [z2 + np.nan_to_num(R / s2 - dof[:, None]) for z2, (R, dof) in zip(Zf, RD)]
            A = [assign(c, cap) for c in C]
            cost = np.array([_total(c, a, cap) for c, a in zip(C, A)])
            cf = np.array([_total(z2, a, cap) for z2, a in zip(Zf, A)])
            if int(np.argmin(cost)) == kb:
                break
    ns = np.array([n for n, _ in combos])
    starts = np.array([s for _, s in combos])
    centre = (starts - 1) + 0.5 * (ns - 1)
    return _decide(side, ns, float(bars_lost), count, float(m.end_bars.angle_offset), starts,
                   centre, cf, cost - cf, cost, sig)


def _total(C: np.ndarray, a: np.ndarray, cap: float) -> float:
    """Total cost of the assignment ``a`` (unpaired rows at ``cap``)."""
    return float(sum(min(C[i, c], cap) if c >= 0 else cap for i, c in enumerate(a)))


def _decide(side, n_bars, bars_lost, count, offset, starts, centre, cf, cs, cost, sig
            ) -> PositionScan:
    best = int(np.argmin(cost))
    in_set = cost <= cost[best] + DCHI2_SET
    fd = fold(centre, count, offset)
    # contiguous runs (in the folded coordinate, gaps of at most one bar) of equally good
    # positions; the claim is the middle of the run holding the best
    vals = np.unique(np.round(fd[in_set], 6))
    runs, start = [], 0
    for k in range(1, len(vals) + 1):
        if k == len(vals) or vals[k] - vals[k - 1] > 1.0 + 1e-9:
            runs.append((float(vals[start]), float(vals[k - 1])))
            start = k
    fb = round(float(fd[best]), 6)
    lo, hi = next(r for r in runs if r[0] - 1e-6 <= fb <= r[1] + 1e-6)
    mid = 0.5 * (lo + hi)
    cand = np.flatnonzero(in_set)
    dist = np.abs(fd[cand] - mid)
    near = cand[dist <= dist.min() + 1e-9]
    chosen = int(near[np.argmin(cost[near])])
    determined = len(runs) == 1 and hi - lo <= 2.0 * POSITION_TOL + 1e-9
    return PositionScan(side=side, n_bars=n_bars, bars_lost=bars_lost, count=count, starts=starts,
                        offset=offset, centre=centre, folded=fd, chi2_freq=cf, chi2_shape=cs, cost=cost,
                        best=best, in_set=in_set, run=(lo, hi), runs=runs, chosen=chosen,
                        determined=bool(determined), shape_sigma=sig)
