"""Unexplained, but located: part, nodes, stiffness or mass, frequency-dependent (issue 9.4).

:func:`exudyn_rotor.loop.diagnosis.localise` correlates the weighted residual (p directions
projected out) with the frequency sensitivities of single stiffness / mass changes. This
module adds the question a single static change cannot answer: does a *support* need a
stiffness that changes from mode to mode? A bearing on a pedestal with its own mass acts on
the shaft with the dynamic stiffness k_eff(omega) = k_b (k_p - m omega^2) /
(k_b + k_p - m omega^2), i.e. a relative change -kappa / (1 - (f/f_c)^2); a flexible end
ring (a rim with its own resonance f_r) acts on its hub with a mass m (1 + alpha r^2 /
(1 - r^2)), r = f / f_r. Both are a static change plus a multiple of g = r^2 / (1 - r^2).
For each bearing (and all bearings together) and each end ring (and both) the residual is
fitted with

    c1_i = f_i d ln f_i / d ln s / sigma_i           (a static change of s)
    c2_i = c1_i g(f_i)                               (the frequency-dependent part)

(both projected orthogonally to the p directions), g = (f / f_ref)^2 (a resonance far above
the band) or r^2 / (1 - r^2) for a grid of resonances f_r across the band, the best one
kept. The location is *frequency-dependent* when the second column lowers chi-square by
more than ``DBIC_MIN`` + 2 ln n (its coefficient and f_r) beyond the first and the pair
explains at least ``MIN_SHARE`` of the residual. :func:`summarise` turns the
best static location and the support test into the report's ``localisation``: part,
nodes, stiffness or mass, frequency-dependent or not, and one plain sentence.
"""
from __future__ import annotations

import numpy as np

DBIC_MIN = 10.0
MIN_SHARE = 0.5
N_RESONANCE_GRID = 24   # resonances tried from half the lowest to twice the highest frequency
G_CLIP = 5.0            # |r^2 / (1 - r^2)| beyond this: the linearisation no longer holds
#: a frequency-dependent support or ring replaces the best static location only when it
#: explains at least this share of what the static location leaves (two columns and a
#: resonance grid always explain a little more than one column)
DYN_GAIN_MIN = 0.25
#: the radial DOFs of a bearing block (v, w, theta, psi)
RADIAL = (1, 2, 4, 5)


def _radial(K6: np.ndarray) -> np.ndarray:
    m = np.zeros(6, bool)
    m[list(RADIAL)] = True
    return np.where(np.outer(m, m), K6, 0.0)


def support_dynamics(bearings, X: np.ndarray, lam: np.ndarray, f: np.ndarray, sig: np.ndarray,
                     proj, rp: np.ndarray) -> list[dict]:
    """Static and frequency-dependent stiffness fits per bearing set (best first).

    bearings: model.bearings; X (n_dof, n) mass-normalised shapes of the fitted modes, lam
    their omega^2, f [Hz] the measured frequencies, sig [Hz] their std; proj: projection
    orthogonal to the p directions; rp: the projected weighted residual.
    """
    if len(f) < 3 or not bearings:
        return []
    cols = []
    for bg in bearings:
        b = slice(6 * (bg.node - 1), 6 * bg.node)
        Xi = X[b, :]
        e = np.real(np.einsum("ij,ij->j", Xi.conj(), _radial(bg.K) @ Xi))   # x^H K x (complex at speed)
        cols.append((bg.node, 0.5 * e / np.maximum(lam, 1e-12) * f / sig))
    sets = [([nd], c) for nd, c in cols]
    if len(cols) > 1:
        sets.append(([nd for nd, _ in cols], np.sum([c for _, c in cols], axis=0)))
    return dynamic_fits(sets, f, proj, rp, "stiffness")


def ring_dynamics(ring_blocks, X: np.ndarray, f: np.ndarray, sig: np.ndarray, proj,
                  rp: np.ndarray) -> list[dict]:
    """Static and frequency-dependent mass fits per end ring (best first).

    A ring that is not rigid (a rim with its own flexibility, resonating at f_rim) acts on
    its hub with an effective mass m (1 + alpha (f/f_rim)^2 / (1 - (f/f_rim)^2)) that grows
    with frequency below the rim's resonance: the same two-column test as for the
    supports, on d ln f / d ln m of the ring's mass and inertia. ring_blocks: [(node, dof
    index array, 6x6 mass block)].
    """
    if len(f) < 3 or not ring_blocks:
        return []
    cols = []
    for nd, ix, Mb in ring_blocks:
        Xi = X[ix, :]
        e = np.real(np.einsum("ij,ij->j", Xi.conj(), Mb @ Xi))
        cols.append((nd, -0.5 * e * f / sig))
    sets = [([nd], c) for nd, c in cols]
    if len(cols) > 1:
        sets.append(([nd for nd, _ in cols], np.sum([c for _, c in cols], axis=0)))
    return dynamic_fits(sets, f, proj, rp, "mass")


def resonance_columns(f: np.ndarray, fref: float, n_grid: int = N_RESONANCE_GRID):
    """(f_res [Hz] or inf, g) shapes of a frequency-dependent relative change: g = (f/fref)^2
    (a resonance far above the band) and g = r^2 / (1 - r^2), r = f / f_res, for a grid of
    resonances from below to above the band (a pedestal's or a rim's own resonance:
    k_eff / k_b - 1 and m_eff / m - 1 both have this shape plus a constant), clipped at
    +-``G_CLIP`` where the linearisation no longer holds."""
    out = [(np.inf, (f / fref) ** 2)]
    lo, hi = 0.5 * float(np.min(f)), 2.0 * float(np.max(f))
    for fr in np.geomspace(lo, hi, n_grid):
        r2 = (f / fr) ** 2
        den = 1.0 - r2
        g = np.where(np.abs(den) > 1e-9, r2 / np.where(den == 0, 1.0, den), G_CLIP)
        out.append((float(fr), np.clip(g, -G_CLIP, G_CLIP)))
    return out


def dynamic_fits(sets, f: np.ndarray, proj, rp: np.ndarray, kind: str) -> list[dict]:
    """For each (nodes, c1raw): a static change (column c1) against a frequency-dependent
    one (columns c1 and c1 g(f), g from :func:`resonance_columns`, the best resonance
    chosen), both projected; frequency-dependent when the extra column (and the chosen
    resonance: two parameters) lowers chi-square by more than DBIC_MIN + 2 ln n. Best
    first."""
    rr = float(rp @ rp)
    n = len(f)
    if rr <= 0 or n < 3:
        return []
    out = []
    for nodes, c1raw in sets:
        w = np.abs(c1raw)
        if w.max(initial=0.0) <= 0:
            continue
        fref = float(np.sum(w * f) / np.sum(w))
        c1 = proj(c1raw)
        if np.linalg.norm(c1) < 1e-12:
            continue
        d1 = float((c1 @ rp) ** 2 / (c1 @ c1))
        best = None
        for fr, g in resonance_columns(f, fref):
            A = np.column_stack([c1, proj(c1raw * g)])
            coef, *_ = np.linalg.lstsq(A, rp, rcond=None)
            d2 = float(rr - np.sum((rp - A @ coef) ** 2))
            if best is None or d2 > best[0] + 1e-12:
                best = (d2, fr, coef)
        d2, fr, coef = best
        # implied relative change per mode (modes where the location matters)
        sel = w >= 0.2 * w.max()
        per_mode = [{"f_hz": float(f[i]), f"{kind}_change": float(rp[i] / c1raw[i])}
                    for i in np.nonzero(sel)[0] if abs(c1raw[i]) > 0]
        dyn = (d2 - d1 > DBIC_MIN + 2.0 * np.log(max(n, 1))) and d2 / rr >= MIN_SHARE
        a, b = float(coef[0]), float(coef[1])
        out.append({"nodes": nodes, "kind": kind, "static_share": d1 / rr, "dynamic_share": d2 / rr,
                    "chi2_reduction_static": d1, "chi2_reduction_dynamic": d2,
                    "frequency_dependent": bool(dyn), "f_ref_hz": fref,
                    "resonance_hz": None if not np.isfinite(fr) else fr,
                    "change_static": a, "change_dynamic_coefficient": b,
                    "per_mode": per_mode[:12]})
    out.sort(key=lambda d: -(d["chi2_reduction_dynamic"] if d["frequency_dependent"]
                             else d["chi2_reduction_static"]))
    return out


def _resonance_text(ev: dict) -> str:
    fr = ev.get("resonance_hz")
    return f"; the change fits a resonance near {fr:.0f} Hz" if fr else ""


def _nodes_text(nodes) -> str:
    nodes = [int(x) for x in nodes]
    if len(nodes) == 1:
        return f"node {nodes[0]}"
    return "nodes " + ", ".join(str(x) for x in nodes[:-1]) + f" and {nodes[-1]}"


def summarise(rows: list[dict], support: list[dict], rr: float, n: int,
              n_unpaired_measured: int = 0, rings: list[dict] | None = None) -> dict:
    """The headline of the localisation: part, nodes, kind, frequency_dependent, sentence."""
    top = rows[0] if rows else None
    d_static = (top["score"] * rr) if top else 0.0
    best_dyn = next((s for s in support if s["frequency_dependent"]), None)
    best_ring = next((s for s in (rings or []) if s["frequency_dependent"]), None)

    def beats_static(ev) -> bool:
        gain = ev["chi2_reduction_dynamic"] - d_static
        return gain > DBIC_MIN and gain >= DYN_GAIN_MIN * max(rr - d_static, 0.0)

    best_dyn = best_dyn if best_dyn is not None and beats_static(best_dyn) else None
    best_ring = best_ring if best_ring is not None and beats_static(best_ring) else None
    extra = (f" {n_unpaired_measured} measured mode(s) have no partner in the model "
             "(e.g. modes of the supports or rings themselves)." if n_unpaired_measured else "")
    if best_ring is not None and (
            best_dyn is None
            or best_ring["chi2_reduction_dynamic"] > best_dyn["chi2_reduction_dynamic"]):
        nodes = best_ring["nodes"]
        what = "end rings" if len(nodes) > 1 else "end ring"
        verb = "behave" if len(nodes) > 1 else "behaves"
        ch = [p["mass_change"] for p in best_ring["per_mode"]]
        sentence = (f"The {what} at {_nodes_text(nodes)} {verb} dynamically: the ring mass and "
                    f"inertia the data need change from mode to mode (between "
                    f"{100 * min(ch, default=0.0):+.0f} % and {100 * max(ch, default=0.0):+.0f} % "
                    f"over the modes that move the rings), as for a ring that is not rigid "
                    f"(a rim or bar overhang with its own flexibility){_resonance_text(best_ring)}."
                    + extra)
        return {"part": "rings", "nodes": [int(x) for x in nodes], "kind": "mass",
                "frequency_dependent": True, "sentence": sentence, "evidence": best_ring}
    if best_dyn is not None:
        nodes = best_dyn["nodes"]
        sup = "supports" if len(nodes) > 1 else "support"
        verb = "behave" if len(nodes) > 1 else "behaves"
        lo = min((p["stiffness_change"] for p in best_dyn["per_mode"]), default=0.0)
        hi = max((p["stiffness_change"] for p in best_dyn["per_mode"]), default=0.0)
        sentence = (f"The {sup} at {_nodes_text(nodes)} {verb} dynamically: the bearing "
                    f"stiffness the data need changes from mode to mode (between {100 * lo:+.0f} % "
                    f"and {100 * hi:+.0f} % over the modes that load the bearings), as for a "
                    f"pedestal or housing with its own mass{_resonance_text(best_dyn)}." + extra)
        return {"part": "bearings/supports", "nodes": [int(x) for x in nodes],
                "kind": "stiffness", "frequency_dependent": True, "sentence": sentence,
                "evidence": best_dyn}
    if top is None:
        return {"part": None, "nodes": [], "kind": None, "frequency_dependent": False,
                "sentence": "The residual could not be located." + extra}
    part = top["part"]
    fam = top.get("family", "")
    sentence = (f"The residual points at the {top['location']}: a {fam} {top['kind']} about "
                f"{100 * top['change']:+.0f} % different from the model explains "
                f"{100 * top['score']:.0f} % of what the tuning leaves, the same at every "
                f"mode (not frequency-dependent)." + extra)
    return {"part": part, "nodes": [int(x) for x in top["nodes"]], "kind": top["kind"],
            "frequency_dependent": False, "sentence": sentence, "evidence": top}
