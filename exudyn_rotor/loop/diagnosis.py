"""Diagnosis: trace the frequency residual to missing physical effects (issues 5 and 9).

1. **Guarded base fit** (:mod:`exudyn_rotor.loop.basefit`): p found globally (Sobol
   starts, robust Hungarian assignment of all measured modes with an unpaired penalty,
   annealed ICP with a Huber fit and a prior), never worse than the model as given on
   that assignment cost; pairs at the chosen p (MAC with shapes, else the robust
   assignment); a sensitivity gate drops pairs whose error p cannot explain (unless a
   shape confirms them); outliers, gated pairs and modes that lost their pair are
   reported. Near-repeated model groups are paired as 2-D subspaces.
   Modes declared at several test speeds are first referred to the median speed, each by
   its paired model mode's own change between the two speeds (:func:`refer_to_one_speed`).
2. **Noise model**: sigma_i = ``std_hz`` of the data; without it an assumed 0.1 %, then
   estimated from the scatter of the best fit (n - k degrees of freedom) and, where the
   estimate differs by more than a factor 2, or where nothing explains an unstructured
   residual whose plausible scatter exceeds the assumption (that of the base tuning, or
   of the best candidate when it lowers the BIC), the diagnosis is repeated with it (said
   in the report).
3. **Significance**: the p-only least-squares residual is *significant* when its
   chi-square p-value, or the Sidak-corrected p-value of its largest normalised error, is
   below ``ALPHA`` (0.5 %); otherwise ``no significant residual`` and no candidate search.
   With fewer modes than p has parameters the search is skipped and the report says why.
4. **Candidates** (:mod:`exudyn_rotor.loop.selection`): every library effect, every
   discrete choice screened, the best refined and hill-climbed over neighbouring choices;
   the best few whose residual is not yet noise are re-paired (ICP, then re-pairing at
   the fitted model to a fixed point: an effect may move modes past the base pairs);
   an effect that changes the model's form (``FORM_EFFECTS``: shear deformation moves
   every bending mode) is searched globally with the effect on (basefit.effect_search);
   BIC = chi2 + k ln n (k counts p too), explained share, leave-one-out hold-out.
5. **Forward selection**: the best candidate must lower BIC by more than ``DBIC_MIN``,
   lower the hold-out error and identify a parameter; while its residual is still
   significant a second (third) effect is screened linearised on top of it and fitted
   jointly, accepted by the same tests. Verdict ``effect found`` needs the final model's
   residual consistent with the noise (p-values >= ``ALPHA_FIT``) and no generic
   single-location probe beating it by ``PROBE_MARGIN``. Every other explanation that fits
   within the noise is listed (ambiguity). The smallest detectable broken-bar fault at
   the data's noise is stated.
6. Otherwise ``unexplained residual`` with a **localisation**: the weighted residual
   (p directions projected out) is correlated with the frequency sensitivities of
   per-element / per-part / per-node stiffness and mass changes, d ln f_i = 1/2
   (phi^T dK phi / lambda - phi^T dM phi), and per support with a stiffness change growing
   with omega^2 (:mod:`exudyn_rotor.loop.locate`): part, nodes, stiffness or mass,
   frequency-dependent or not, in one sentence.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..assembly.armature import armature_coupling
from ..assembly.shaft_element import shaft_contributions
from ..blas import blas_limited
from ..assembly.system import assemble
from ..model.errors import MeasuredDataError
from ..model.schema import RotorModel
from .effects.spin_speed import speed_offset
from .basefit import (BaseFit, data_sigma, effect_search, final_pairing,  # noqa: F401
                      guarded_base_fit, make_target, modal_of, pair_for_fit)
from .effects import EFFECTS, get_effect
from .locate import ring_dynamics, summarise, support_dynamics
from .measured import MeasuredData
from .mesh import Numbering, map_data, mesh_check, refine_model
from .pairing import Pairing
from .selection import (ALPHA_FIT, DBIC_MIN, Candidate, accept, add_effect, bic,  # noqa: F401
                        make_candidate,
                        fit_effect, holdout, repair_candidates, residual_tests)
from .sensitivity import CachedAssembler
from .updating import ASSUMED_REL_STD, RIGID_HZ, FitResult, Problem, Target


def error_summary(target: Target, f_model: np.ndarray, indices, mask=None) -> dict:
    """rms_rel, max_rel, per_mode (measured label, model mode, f's, rel_error, z)."""
    m = np.ones(target.n, bool) if mask is None else np.asarray(mask, bool)
    rel = (f_model - target.f_meas) / target.f_meas
    z = (f_model - target.f_meas) / target.sigma
    per = [{"measured": target.labels[i], "model_mode": int(indices[i]) + 1,
            "f_measured": float(target.f_meas[i]), "f_model": float(f_model[i]),
            "rel_error": float(rel[i]), "z": float(z[i])} for i in range(target.n) if m[i]]
    r = rel[m]
    return {"rms_rel": float(np.sqrt(np.mean(r ** 2))) if r.size else None,
            "max_rel": float(np.max(np.abs(r))) if r.size else None, "per_mode": per}


# ---------------------------------------------------------------------------
# localisation
# ---------------------------------------------------------------------------
_FAM_DOFS = {"lateral": (1, 2, 4, 5), "torsion": (3,), "axial": (0,)}


def _family_mask(n_dof_block: int, fam: str) -> np.ndarray:
    m = np.zeros(n_dof_block, bool)
    for d in _FAM_DOFS[fam]:
        m[d::6] = True
    return m


def location_matrices(model: RotorModel, names: Numbering | None = None):
    """(label, part, nodes, family, kind, 'K' or 'M', index array, sub-matrix) per location;
    labels and nodes in the numbering ``names`` (default: the model's own)."""
    nn = names or Numbering()
    out = []
    for c in shaft_contributions(model):
        n1, n2 = c.nodes
        for fam in ("lateral", "torsion", "axial"):
            mk = _family_mask(12, fam)
            out.append((f"{nn.element_text(n1, n1, n2)} {fam} stiffness", "shaft",
                        nn.nodes([n1, n2]), fam, "K", c.dofs, np.where(np.outer(mk, mk), c.K, 0.0)))
    sysm = assemble(model)
    n_nodes = model.n_nodes
    Mtot = sysm.M
    for nd in range(1, n_nodes + 1):
        b = np.arange(6 * (nd - 1), 6 * nd)
        for fam in ("lateral", "torsion", "axial"):
            mk = _family_mask(6, fam)
            sub = np.where(np.outer(mk, mk), Mtot[np.ix_(b, b)], 0.0)
            if np.any(sub):
                part = "rings" if nd > model.n_shaft_nodes else "shaft/bodies"
                out.append((f"{nn.node_text(nd)} {fam} mass/inertia", part, nn.nodes([nd]), fam,
                            "M", b, sub))
    for bg in model.bearings:
        b = np.arange(6 * (bg.node - 1), 6 * bg.node)
        for d, lab in ((1, "v"), (2, "w")):
            sub = np.zeros((6, 6)); sub[d, :] = bg.K[d, :]; sub[:, d] = bg.K[:, d]
            if np.any(sub):
                out.append((f"bearing '{bg.name}' ({nn.node_text(bg.node)}) k_{lab}", "bearings",
                            nn.nodes([bg.node]), "lateral", "K", b, sub))
    a = model.armature
    if a is not None:
        kts = a.pair_torsion_stiffness(model.p[0], model.p[1])
        for j, kt in enumerate(kts):
            n1, n2 = a.nodes[j], a.nodes[j + 1]
            idx = np.r_[6 * (n1 - 1):6 * n1, 6 * (n2 - 1):6 * n2]
            for fam, kk in (("lateral", (0.0, 0.0, a.k_oh)), ("torsion", (0.0, kt, 0.0)),
                            ("axial", (a.k_ax, 0.0, 0.0))):
                sub = armature_coupling(*kk)
                if np.any(sub):
                    out.append((f"armature coupling {nn.user_node(n1)}-{nn.user_node(n2)} {fam}",
                                "armature_coupling", nn.nodes([n1, n2]), fam, "K", idx, sub))
    if model.end_bars is not None:
        Kb = sysm.parts["bars"].K
        for s in model.end_bars.sides:
            idx = np.r_[6 * (s.packet_node - 1):6 * s.packet_node,
                        6 * (s.ring_node - 1):6 * s.ring_node]
            sub = Kb[np.ix_(idx, idx)]
            for fam in ("lateral", "torsion", "axial"):
                mk = _family_mask(12, fam)
                out.append((f"end bars {s.side} ({nn.user_node(s.packet_node)}-"
                             f"{nn.user_node(s.ring_node)}) {fam}", "bars",
                             nn.nodes([s.packet_node, s.ring_node]), fam, "K", idx,
                            np.where(np.outer(mk, mk), sub, 0.0)))
    return out


def ring_mass_blocks(model: RotorModel) -> list:
    """[(ring node, its 6 global DOF indices, its 6x6 mass block)] of the end rings."""
    rings = [r.node for r in (model.rings or [])]
    if not rings:
        return []
    M = assemble(model).M
    out = []
    for nd in rings:
        b = np.arange(6 * (nd - 1), 6 * nd)
        out.append((nd, b, np.asarray(M[np.ix_(b, b)])))
    return out


def _tie_key(k):
    """Ties of equal scores in a stable order: node numbers numerically, names by name."""
    return (0, int(k), "") if isinstance(k, (int, np.integer)) else (1, 0, str(k))


def localise(base_fit: FitResult, target: Target, top: int = 6,
             n_unpaired_measured: int = 0, names: Numbering | None = None) -> dict:
    """Where the residual's sensitivity points: locations, DOF families, parts, nodes.

    For each location l (a stiffness or mass sub-matrix) the column
    c_il = f_i d ln f_i / d ln s_l / sigma_i is correlated with the weighted residual
    r_i = (f_meas - f_model) / sigma_i after both are projected orthogonally to the
    base-parameter Jacobian. score = (c.r)^2 / (|c|^2 |r|^2): the share of the residual a
    single relative change of that location explains; ``change`` = c.r / |c|^2 is that
    relative change (e.g. -0.3 = 30 % softer / lighter). Locations that would need a change
    below -100 % (a negative stiffness or mass) are dropped. Every node and label is in the
    numbering ``names`` (the user's, when the diagnosis runs on a refined mesh).
    """
    nn = names or Numbering()
    st = base_fit.state
    idx = base_fit.indices
    if st.at_speed:
        # complex whirl shapes of arbitrary phase: phase-invariant forms x^H A x / x^H M x
        # (the real part of such a shape is an arbitrary direction of the whirl orbit)
        X = st.shapes[:, idx]
        X = X / np.sqrt(np.maximum(np.real(np.einsum("ij,ij->j", X.conj(), st.M @ X)), 1e-300))
    else:
        X = st.shapes[:, idx]
    lam = np.maximum(st.lam[idx], 1e-12)
    f = target.f_meas
    sig = target.sigma
    r = (target.f_meas - base_fit.f_model) / sig
    # base-parameter directions, projected out
    Jp = np.zeros((target.n, 0))
    pb = Problem(base_fit.model, target)
    try:
        Jp = pb.jacobian(pb.theta_prior, base_fit.model, st, idx) / sig[:, None]
    except Exception:  # pragma: no cover - localisation must not fail the report
        pass
    # an orthonormal basis of the p directions the data can see: a p that moves no fitted
    # mode gives a round-off column whose QR direction would be arbitrary (and project out
    # a random part of the residual), so only singular values above 1e-8 of the largest
    Q = np.zeros((target.n, 0))
    if Jp.size:
        U, sv, _ = np.linalg.svd(Jp, full_matrices=False)
        Q = U[:, sv > 1e-8 * max(sv.max(initial=0.0), 1e-300)]

    def proj(v):
        return v - Q @ (Q.T @ v)

    rp = proj(r)
    rr = float(rp @ rp)
    rows = []
    for label, part, nodes, fam, kind, ix, sub in location_matrices(base_fit.model, nn):
        Xi = X[ix, :]
        e = np.real(np.einsum("ij,ij->j", Xi.conj(), sub @ Xi))      # x^H A x (complex at speed)
        dlnf = 0.5 * e / lam if kind == "K" else -0.5 * e
        c = proj(dlnf * f / sig)
        cc = float(c @ c)
        if cc <= 1e-12 or rr <= 0:
            continue
        cr = float(c @ rp)
        if cr / cc < -1.0:
            continue   # would need a negative stiffness / mass: not a physical explanation
        rows.append({"location": label, "part": part, "nodes": nodes, "family": fam,
                     "kind": "stiffness" if kind == "K" else "mass",
                     "score": cr * cr / (cc * rr), "change": cr / cc})
    # order by score to 1e-9 (scores equal to round-off, e.g. of locations that see the
    # residual alike, must not be ordered by the last bits: the report would depend on the
    # eigen-solver's phase or the machine's BLAS), ties by their first appearance
    rows.sort(key=lambda d: -round(d["score"], 9))

    def agg(key):
        best = {}
        for d in rows:
            ks = d[key] if key != "nodes" else d["nodes"]
            for k in (ks if isinstance(ks, list) else [ks]):
                if k not in best or d["score"] > best[k]:
                    best[k] = d["score"]
        return dict(sorted(best.items(), key=lambda kv: (-round(kv[1], 9), _tie_key(kv[0]))))

    sup = support_dynamics(base_fit.model.bearings, X, lam, f, sig, proj, rp)
    rings = ring_dynamics(ring_mass_blocks(base_fit.model), X, f, sig, proj, rp)
    for ev in sup + rings:
        ev["nodes"] = nn.nodes(ev["nodes"])
    head = summarise(rows, sup, rr, target.n, n_unpaired_measured, rings=rings)
    return {"method": "correlation of the p-projected weighted residual with d ln f / d ln(s) "
                      "of each location's stiffness or mass; per support also a stiffness "
                      "change growing with omega^2 (frequency-dependent support)",
            "supports": sup[:3], "rings": rings[:3],
            "top_locations": rows[:top],
            "families": agg("family"), "parts": agg("part"),
            "node_scores": dict(list(agg("nodes").items())[:6]),
            "residual_share_beyond_p": float(rr / max(float(r @ r), 1e-300)), **head}


# ---------------------------------------------------------------------------
# the whole diagnosis
# ---------------------------------------------------------------------------
ALPHA = 0.005        # significance of the base residual (each of two tests)
PROBE_MARGIN = 10.0  # a generic single-location probe beating the library by this -> unexplained
MAX_EFFECTS = 3      # forward selection stops at this many effects
NOISE_RERUN = (0.5, 2.0)   # re-run with the estimated noise outside this ratio to the assumed
STRUCTURED_SHARE = 0.5     # one location explaining this share: a residual is not noise
GATED_MAX_SHARE = 0.2      # a gate dropping more than this share of the pairs drops the signal
NOISE_MAX_REL = 3e-3       # an estimated frequency scatter above 0.3 % is not taken for noise
#: effects that change the model's form (every mode of a family moves, no location): each
#: gets a global search of its own (p and its parameters, basefit.effect_search)
FORM_EFFECTS = ("shear_deformation",)


@dataclass
class Diagnosis:
    verdict: str
    chosen: Candidate | None          # the accepted model (dominant effect first)
    candidates: list                  # single-effect candidates, ranked by BIC
    base_fit: FitResult
    base_tests: dict
    target: Target
    pairing: Pairing          # measured modes paired with the final ("after") model
    nominal_f: np.ndarray
    nominal_idx: np.ndarray
    holdout: dict
    localisation: dict | None
    noise: dict
    messages: list
    timing_s: float
    model: RotorModel
    data: MeasuredData
    steps: list = field(default_factory=list)         # error after each added effect
    alternatives: list = field(default_factory=list)  # explanations that fit as well
    base: BaseFit | None = None
    detectability: dict = field(default_factory=dict)
    search_skipped: str | None = None
    mesh: dict = field(default_factory=dict)     # discretization check (issue 9.6)
    #: the user's node numbering of the model diagnosed (maps a refined mesh's nodes back)
    user_nodes: Numbering = field(default_factory=Numbering)


def _pair_rounds(model: RotorModel, data: MeasuredData, speed: float, asm: CachedAssembler,
                 max_rounds: int = 4):
    """(target, pairing, p-only fit, nominal modal, nominal pairing) of the guarded base fit."""
    b = guarded_base_fit(model, data, speed, asm)
    return b.target, b.pairing, b.fit, b.nominal_modal, b.nominal_pairing


def test_speed(data: MeasuredData) -> tuple[float, list[str]]:
    """The reference test speed [rpm] of the diagnosis (the declared speed, or the median
    when modes declare several: each mode is then referred to it by
    :func:`refer_to_one_speed`) and any message about it."""
    sp = data.speeds() if data.modes else np.zeros(1)
    if len(sp) == 1:
        return float(sp[0]), []
    med = float(np.median([m.speed_rpm for m in data.modes]))
    return med, [f"modes declare {len(sp)} different speeds; the diagnosis runs at the median "
                 f"{med:g} rpm with each mode evaluated at its own speed (see below)"]


SPEED_STEPS = 4      # continuation steps when following a mode from one speed to another


def refer_to_one_speed(model: RotorModel, data: MeasuredData, speed: float,
                       asm: CachedAssembler | None = None) -> tuple[MeasuredData, list[str], list]:
    """Modes measured at several speeds, referred to ``speed``: each measured mode paired
    (at ``speed``, the model as given) with a model mode, that mode followed by continuity
    (:func:`~exudyn_rotor.loop.updating.track`, ``SPEED_STEPS`` steps) to the mode's own
    speed, and the measured frequency shifted by the model's change between the two speeds,
    f_i - (f_model(Omega_i) - f_model(Omega_ref)). The speed dependence is the model's
    (gyroscopics, spin effects); p changes it only to second order. Returns (data at one
    speed, messages, per-mode shifts)."""
    from dataclasses import replace

    from .sensitivity import solve
    from .updating import track
    if len(data.speeds()) <= 1:
        return data, [], []
    asm = asm or CachedAssembler()
    M, G, K = asm.matrices(model)
    off = speed_offset(model)
    st_ref = solve(M, G, K, speed + off)
    pairing = final_pairing(modal_of(model, speed), data, data_sigma(data))
    by = pairing.by_measured()
    modes, shifts, left = [], [], []
    for m in data.modes:
        p = by.get(m.label)
        if m.speed_rpm == speed:
            modes.append(m)
            continue
        if p is None:
            left.append(m.label)
            modes.append(replace(m, speed_rpm=speed))
            continue
        k = p.model_index - 1
        ref_x, ref_f, st = st_ref.shapes[:, [k]], st_ref.freq_hz[[k]], st_ref
        for om in np.linspace(speed, m.speed_rpm, SPEED_STEPS + 1)[1:]:
            st = solve(M, G, K, om + off)
            j = int(track(st, ref_x, ref_f)[0])
            ref_x, ref_f = st.shapes[:, [j]], st.freq_hz[[j]]
        d = float(ref_f[0] - st_ref.freq_hz[k])
        shifts.append({"measured": m.label, "speed_rpm": float(m.speed_rpm), "shift_hz": d})
        modes.append(replace(m, frequency_hz=float(m.frequency_hz - d), speed_rpm=speed))
    big = max(shifts, key=lambda q: abs(q["shift_hz"]), default=None)
    msgs = [f"{len(shifts)} modes measured at other speeds referred to {speed:g} rpm by the "
            "model's own speed dependence" + (f" (largest shift {big['shift_hz']:+.3g} Hz, mode "
                                              f"{big['measured']} at {big['speed_rpm']:g} rpm)"
                                              if big else "")]
    if left:
        msgs.append("modes at other speeds without a model partner, taken as they are: " + ", ".join(left))
    return replace(data, modes=modes), msgs, shifts


def detectable_broken_bars(model: RotorModel, target: Target, base: FitResult,
                           asm: CachedAssembler) -> dict:
    """Smallest loss (in bars) of one bar group per side that the data's noise lets the
    loop detect, linearised: b bars lost shift the weighted residual by b c (c the
    sensitivity at b = 0 with the p directions projected out). The loop detects the fault
    when (a) the p-only residual is significant, i.e. its expected chi-square dof + b^2 |c|^2
    reaches the ALPHA critical value or the largest mode shift b max|c_i| reaches the
    Sidak-corrected critical z, and (b) the fault lowers chi-square by b^2 |c|^2 >=
    DBIC_MIN + ln n (the BIC test of one added parameter): b_min = max(b_significant, b_bic).
    The position hardly matters (the frequencies do not depend on it to first order), so
    one group of one bar at bar 1 stands for every position."""
    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import norm

    eff = get_effect("broken_bars")
    if not eff.applicable(model) or target.n < 4:
        return {}
    n = target.n
    dof = max(n - base.k, 1)
    need_bic = DBIC_MIN + np.log(n)
    need_chi2 = float(chi2_dist.isf(ALPHA, dof)) - dof
    z_max = float(norm.isf(0.5 * (1.0 - (1.0 - ALPHA) ** (1.0 / n))))
    pb0 = Problem(model, target, assembler=asm)
    start = {nm: v for nm, v in zip(base.names, base.values)}
    Jp = pb0.jacobian(base.theta, base.model, base.state, base.indices) / target.sigma[:, None]
    Q = np.linalg.qr(Jp)[0]
    out, parts = {}, {}
    for s in model.end_bars.sides:
        ch = {"side": s.side, "bar": 1, "n_bars": 1}
        pb = Problem(model, target, eff, ch, asm, start={**start, "bars_lost": 0.0})
        th = pb.theta0
        m, st, idx, _ = pb.evaluate(th)
        c = pb.jacobian(th, m, st, idx)[:, -1] / target.sigma
        c = c - Q @ (Q.T @ c)
        cc = float(c @ c)
        if cc <= 0:
            out[s.side] = None
            continue
        b_bic = float(np.sqrt(need_bic / cc))
        b_sig = min(float(np.sqrt(need_chi2 / cc)), z_max / float(np.max(np.abs(c))))
        out[s.side] = max(b_bic, b_sig)
        parts[s.side] = {"bic": b_bic, "significance": b_sig,
                         "z_norm_per_bar": float(np.sqrt(cc))}
    return {"broken_bars_min_bars_lost": out, "broken_bars_criteria": parts,
            "note": "smallest stiffness loss [bars] of one bar group per side that makes the "
                    f"p-only residual significant (alpha {ALPHA}) and passes the BIC test of the "
                    "fault (linearised, p directions projected out, at this noise); a smaller "
                    "fault is within the noise"}


def _summary_step(target: Target, c: Candidate) -> dict:
    e = error_summary(target, c.fit.f_model, c.fit.indices)
    return {"effects": [n for n, _ in c.effects], "chi2": c.fit.chi2, "bic": c.bic,
            "rms_rel": e["rms_rel"], "max_rel": e["max_rel"], "p_chi2": c.tests["p_chi2"]}


def _probe_bic(loc: dict, base: FitResult) -> tuple[float, dict | None]:
    pr = loc["top_locations"][0] if loc["top_locations"] else None
    if pr is None:
        return np.inf, None
    rr2 = loc["residual_share_beyond_p"] * base.chi2
    return base.chi2 - pr["score"] * rr2 + (base.k + 1) * np.log(max(base.n, 1)), pr


def _mesh_step(model, data, speed, asm, rel_std, bf: BaseFit, msgs):
    """Discretization check; switch to the refined model when the mesh error exceeds the
    noise and the data prefer the refined model (lower p-only chi-square)."""
    if bf.fit is None or bf.target.n < 2:
        return {}, model, data, bf
    try:
        mc = mesh_check(model, bf.fit, bf.target, speed)
    except Exception as e:  # pragma: no cover - the check must not fail the diagnosis
        msgs.append(f"discretization check failed ({e}); diagnosed on the model as given")
        return {}, model, data, bf
    mc = {k: v for k, v in mc.items() if k != "per_mode"} | {
        "largest_changes": sorted(mc["per_mode"], key=lambda q: -abs(q["change_z"]))[:5]}
    mc["diagnosed_on"] = "model as given"
    if not mc["mesh_limited"]:
        return mc, model, data, bf
    w = mc["worst_mode"]
    c0, c1 = mc["chi2_as_given"], mc["chi2_refined_same_p"]
    text = (f"the model's discretization error exceeds the noise: splitting every shaft element "
            f"moves mode {w['measured']} ({w['f_coarse']:.1f} Hz) by {100 * w['change_rel']:+.3f} % "
            f"({w['change_z']:+.1f} std)")
    if mc["data_follow_refinement"] and c1 < c0 - DBIC_MIN:
        fine, nmap = refine_model(model)
        fdata = map_data(data, nmap)
        fbf = guarded_base_fit(fine, fdata, speed, asm, rel_std=rel_std)
        if fbf.fit is None or fbf.target.n < bf.target.n:
            msgs.append(text + "; the refined model pairs fewer modes, so the diagnosis stays "
                        "on the model as given")
            return mc, model, data, bf
        mc["diagnosed_on"] = "refined model"
        msgs.append(text + f"; the residual follows the refinement (coefficient {mc['beta']:.2f} +- "
                    f"{mc['beta_se']:.2f}; chi2 at the same p {c1:.1f} vs {c0:.1f}), so the diagnosis runs on it ({fine.shaft.n_elements} elements; "
                    "node k of the given model is node 2k-1 there, sensors mapped)")
        return mc, fine, fdata, fbf
    msgs.append(text + f"; the residual does not follow the refinement (coefficient "
                f"{mc['beta']:.2f} +- {mc['beta_se']:.2f}), so the diagnosis stays on the model as given")
    return mc, model, data, bf


def _form_search(model, data, target: Target, cands: list, base: FitResult, asm) -> list:
    """Candidates of a ``FORM_EFFECTS`` effect whose residual is not yet noise are searched
    globally with the effect on (:func:`basefit.effect_search`): the base fit's pairs and p
    are no start for an effect that moves every bending mode beyond the noise (the base
    search then pairs a minority of the modes, or p absorbs the effect). The searched fit
    replaces the candidate's when its chi-square is lower (same modes)."""
    out = list(cands)
    for k, c in enumerate(out):
        if c.name not in FORM_EFFECTS or len(c.effects) != 1 or c.ok_fit():
            continue
        try:
            rep = effect_search(model, data, target,
                                [(get_effect(n), ch) for n, ch in c.effects], asm)
        except (ValueError, np.linalg.LinAlgError):
            rep = None
        if rep is None or not rep[0].chi2 < c.fit.chi2 - 1e-6:
            continue
        nc = make_candidate(rep[1], rep[0], base.chi2, screened=c.screened,
                            alternatives=c.alternatives, notes=list(c.notes))
        nc.target = rep[1]
        nc.notes.append(f"{nc.name}: searched globally with the effect on (p and its parameters; "
                        "the effect moves every mode past the base tuning's pairs)")
        out[k] = nc
    out.sort(key=lambda c: c.bic)
    return out


def untestable(c: Candidate, target: Target) -> bool:
    """True when candidate ``c`` cannot be tested against the noise: as many fitted
    parameters as paired modes (no degrees of freedom) while the noise is assumed (no
    std_hz). Such a fit reproduces any n numbers, noise included (seed-501 case 63: five
    modes of noise only at 0.22 %, judged at the assumed 0.1 %, 'explained' by an added
    mass of 2 kg), and with no residual left the scatter of the data cannot be estimated
    either; with std_hz given the base residual's significance is a real test, and the
    largest residual is still tested (selection.residual_tests)."""
    return bool(target.sigma_assumed and c.tests["dof"] < 1)


def _select(model, target, base, cands, names, asm, loc, msgs, data=None):
    """Forward selection (verdict, chosen, steps, reasons)."""
    h0, _ = holdout(target, base)
    b = cands[0]
    ok, reasons = accept(b, base, h0, b.name)
    if not ok:
        return "unexplained residual", None, [], reasons
    current, steps = b, [_summary_step(target, b)]
    while not current.ok_fit() and len(current.effects) < MAX_EFFECTS:
        adds = add_effect(model, target, current, names, asm, data=data)
        if not adds:
            break
        nb = adds[0]
        added = nb.effects[-1][0]
        ok2, r2 = accept(nb, current.fit, current.holdout_chi2, added)
        reasons += r2
        if not ok2:
            break
        current = nb
        steps.append(_summary_step(target, nb))
    reasons.append(f"residual after {' + '.join(n for n, _ in current.effects)}: chi2 p = "
                   f"{current.tests['p_chi2']:.2g}, max|z| p = {current.tests['p_max']:.2g} "
                   f"(need >= {ALPHA_FIT})")
    bic_probe, pr = _probe_bic(loc, base)
    ok_probe = not (bic_probe < current.bic - PROBE_MARGIN)
    reasons.append(f"best single-location probe ({pr['location'] if pr else '-'}) BIC "
                   f"{bic_probe:.1f} vs candidate {current.bic:.1f} (probe must not be lower by "
                   f"> {PROBE_MARGIN})")
    if current.ok_fit() and ok_probe:
        return "effect found", current, steps, reasons
    return "unexplained residual", None, steps, reasons


def _alternatives(cands, chosen: Candidate, base: FitResult) -> list:
    """Every other explanation that fits within the noise (ambiguity said out loud)."""
    out = []
    b0 = bic(base)
    for c in cands:
        if c.ok_fit() and b0 - c.bic > DBIC_MIN and (c.name, c.choice) != (chosen.name, chosen.choice):
            out.append({"effect": c.name, "choice": c.choice, "bic": c.bic,
                        "delta_bic_vs_chosen": c.bic - chosen.bic,
                        "parameters": {k: v["value"] for k, v in c.effect_parameters().items()}})
    if len(chosen.effects) == 1:
        for a in chosen.alternatives:
            out.append({"effect": chosen.name, "choice": a["choice"], "chi2": a["chi2"],
                        "delta_chi2_vs_chosen": a["chi2"] - chosen.fit.chi2,
                        "parameters": a["parameters"]})
    return out


def _diagnose(model, data, names, progress, rel_std, t0) -> Diagnosis:
    from tqdm import tqdm
    asm = CachedAssembler()
    speed, msgs = test_speed(data)
    data, m_sp, _ = refer_to_one_speed(model, data, speed, asm)
    msgs += m_sp
    bf = guarded_base_fit(model, data, speed, asm, rel_std=rel_std)
    target, pairing, base = bf.target, bf.pairing, bf.fit
    if target.n < 1:          # nothing to fit: say why instead of failing inside the fit (issue 8)
        fm = data.frequencies()
        fk = [m.frequency_hz for m in modal_of(model, speed).modes if m.frequency_hz > RIGID_HZ]
        raise MeasuredDataError(data.source, "pairing", f"no measured mode ({fm.min():.4g}..{fm.max():.4g} Hz) "
                                f"pairs with a model mode at {speed:g} rpm (model modes "
                                f"{min(fk, default=0):.4g}..{max(fk, default=0):.4g} Hz)",
                                "measured modes of this rotor (frequencies within about 15 % of model modes, "
                                "matching characters or shapes)")
    mesh, model, data, bf = _mesh_step(model, data, speed, asm, rel_std, bf, msgs)
    numbering = (Numbering.of_refined(model, mesh["node_map"])
                 if mesh.get("diagnosed_on") == "refined model" else Numbering())
    n_msgs = len(msgs)       # messages from here on speak the diagnosed model's numbering
    target, pairing, base = bf.target, bf.pairing, bf.fit
    msgs += bf.messages
    if bf.gated:
        msgs.append("pairs rejected by the sensitivity gate: " + ", ".join(
            f"{g['measured']} ({g['f_measured']:.1f} Hz, {100 * g['rel_error']:+.1f} %)" for g in bf.gated))
    if bf.lost:
        msgs.append("measured modes that lost their pair with the model as given: " + ", ".join(
            f"{x['measured']} ({x['f_measured']:.1f} Hz)" for x in bf.lost))
    if bf.outliers:
        msgs.append("outliers of the robust base fit (a wrong pair, or the modes a missing effect "
                    "moves most): " + ", ".join(f"{o['measured']} ({o['f_measured']:.1f} Hz, "
                                                f"z = {o['z']:+.1f})" for o in bf.outliers))
    pn = Problem(model, target, assembler=asm, fix_base=True)
    _, _, nom_idx, nom_f = pn.evaluate(np.zeros(0))
    base_tests = residual_tests((base.f_model - target.f_meas) / target.sigma, base.k)
    significant = base_tests["p_chi2"] < ALPHA or base_tests["p_max"] < ALPHA
    if bf.gated and bf.full_fit is not None and (
            not significant or len(bf.gated) > GATED_MAX_SHARE * bf.full_target.n):
        # the modes a large effect moves most are exactly those the gate drops: they are a
        # residual (never 'no significant residual' while modes are dropped), and a gate
        # dropping a large share of the modes rejects no outliers but the signal; they stay
        # in the target, re-paired under each candidate's own parameters
        target, base = bf.full_target, bf.full_fit
        _, _, nom_idx, nom_f = Problem(model, target, assembler=asm, fix_base=True).evaluate(np.zeros(0))
        base_tests = residual_tests((base.f_model - target.f_meas) / target.sigma, base.k)
        significant = base_tests["p_chi2"] < ALPHA or base_tests["p_max"] < ALPHA
        msgs.append(f"the {len(bf.gated)} gated mode(s) are kept in the target: a residual the "
                    "base tuning p cannot explain; each candidate is re-paired with them")
    noise = {"source": (f"assumed {100 * (rel_std or ASSUMED_REL_STD):.3g} % of frequency (no "
                        "std_hz in the data)") if target.sigma_assumed else "std_hz of the data",
             "assumed_rel_std": (rel_std or ASSUMED_REL_STD) if target.sigma_assumed else None,
             "alpha": ALPHA, "base_fit": base_tests, "significant": bool(significant),
             "base_fit_rounds": bf.rounds, "gated_pairs": bf.gated, "lost_pairs": bf.lost,
             "outliers": bf.outliers}
    skipped = None
    dof = target.n - base.k
    if dof < 1:
        skipped = (f"candidate search skipped: {target.n} paired modes for {base.k} base "
                   f"parameters p leave no degrees of freedom, so no effect can be fitted or "
                   f"tested (measure more modes to diagnose)")
        msgs.append(skipped)
        names = []
    if not significant and skipped is None:
        skipped = ("candidate search skipped: the base tuning's residual is within the noise "
                   f"(chi2 p = {base_tests['p_chi2']:.3g}, max|z| p = {base_tests['p_max']:.3g}, "
                   f"both >= {ALPHA})")
        names = [n for n in names if n == "broken_bars"]   # kept for the detectability only
        search = []
    else:
        search = names
    cands = []
    for nm in tqdm(search, desc="candidates", disable=not progress, leave=False):
        eff = get_effect(nm)
        if not eff.applicable(model):
            msgs.append(f"{nm}: not applicable to this model")
            continue
        cands.append(fit_effect(model, target, nm, base, asm, data=data, start_fit=bf.robust_fit))
    cands.sort(key=lambda c: c.bic)
    cands = repair_candidates(model, target, cands, base, asm, data)
    cands = _form_search(model, data, target, cands, base, asm)
    h0, pred0 = holdout(target, base)
    loc = localise(base, target, n_unpaired_measured=len(bf.pairing.unpaired_measured),
                   names=numbering)
    chosen, verdict, reasons, steps, alts = None, "no significant residual", [], [], []
    if significant and skipped is None:
        verdict = "unexplained residual"
        if cands and untestable(cands[0], target):
            c0 = cands[0]
            reasons = [f"{c0.name}: {c0.fit.k} parameters (p and the effect's) for {target.n} "
                       "paired modes leave no degrees of freedom and the noise is not given "
                       "(no std_hz): its residual cannot be compared with the noise, so the "
                       "effect is not claimed (measure more modes or give std_hz)"]
            msgs.append(reasons[0])
        elif cands:
            verdict, chosen, steps, reasons = _select(model, target, base, cands, names, asm,
                                                      loc, msgs, data=data)
    if chosen is not None:
        alts = _alternatives(cands, chosen, base)
        if alts:
            msgs.append("ambiguous: " + "; ".join(
                f"{a['effect']} ({get_effect(a['effect']).describe_choice(a['choice'])})"
                for a in alts) + " also fit within the noise")
        msgs += chosen.notes if len(chosen.effects) == 1 else []
    if verdict != "unexplained residual":
        loc = None
    after_fit = chosen.fit if chosen is not None else base
    pred_after = chosen.holdout_pred if chosen is not None else pred0
    after_name = " + ".join(n for n, _ in chosen.effects) if chosen else "base tuning p only"
    hold = {"scheme": "leave-one-out: each mode predicted by the fit to all other modes "
                      "(linearised at the converged fit, PRESS z_i / (1 - h_ii))",
            "before": error_summary(target, pred0, base.indices),
            "after": error_summary(target, pred_after, after_fit.indices),
            "before_model": "base tuning p only", "after_model": after_name,
            "chi2_before": h0, "chi2_after": chosen.holdout_chi2 if chosen else h0}
    noise["verdict_reasons"] = reasons
    det = {}
    if "broken_bars" in names and dof >= 1:
        try:
            det = detectable_broken_bars(model, target, base, asm)
        except Exception as e:  # pragma: no cover - a statement must not fail the report
            msgs.append(f"detectability of broken bars not computed ({e})")
    try:
        pairing = final_pairing(modal_of(after_fit.model, speed), data,
                                data_sigma(data, rel_std, dict(zip(target.labels, target.sigma))))
    except Exception as e:  # pragma: no cover - keep the fitting pairing then
        msgs.append(f"final re-pairing failed ({e}); pairs are those of the base tuning")
    msgs[n_msgs:] = [numbering.text(m) for m in msgs[n_msgs:]]
    return Diagnosis(verdict=verdict, chosen=chosen, candidates=cands, base_fit=base,
                     base_tests=base_tests, target=target, pairing=pairing, nominal_f=nom_f,
                     nominal_idx=nom_idx, holdout=hold, localisation=loc, noise=noise,
                     messages=msgs, timing_s=time.perf_counter() - t0, model=model, data=data,
                     steps=steps, alternatives=alts, base=bf, detectability=det,
                     search_skipped=skipped, mesh=mesh, user_nodes=numbering)


def estimate_noise(d: Diagnosis) -> dict:
    """Relative frequency noise from the scatter of the best fit (the chosen model, else
    the base tuning): sqrt(sum rel^2 / (n - k)), k counting every fitted parameter."""
    fit = d.chosen.fit if d.chosen is not None else d.base_fit
    return _scatter(fit, d.target, "chosen model" if d.chosen is not None else "base tuning p")


def _scatter(fit: FitResult, target: Target, source: str) -> dict:
    rel = (fit.f_model - target.f_meas) / target.f_meas
    dof = target.n - fit.k
    if dof < 1:
        return {"rel_std": None, "dof": dof, "from": "no degrees of freedom"}
    return {"rel_std": float(max(np.sqrt(rel @ rel / dof), 1e-5)), "dof": int(dof), "from": source}


def candidate_noise(d: Diagnosis) -> dict | None:
    """When nothing was chosen: the scatter of the best candidate by BIC with degrees of
    freedom left (its own pairs),
    if it lowers the base tuning's BIC. A large effect judged at a too small assumed noise
    leaves a residual above it and is rejected, while the base tuning's scatter contains the
    effect itself (seed-47 case 24: spin speed, true noise 0.28 %, judged at 0.1 %)."""
    if d.chosen is not None or not d.candidates or d.base_fit is None:
        return None
    # a candidate without degrees of freedom leaves no scatter to estimate the noise from
    testable = [c for c in d.candidates if c.tests["dof"] >= 1]
    if not testable:
        return None
    best = min(testable, key=lambda c: c.bic)
    if not best.bic < bic(d.base_fit):
        return None
    tg = best.target if best.target is not None else d.target
    est = _scatter(best.fit, tg, f"best candidate ({' + '.join(n for n, _ in best.effects)})")
    if est["rel_std"] is None:
        return None
    try:
        loc = localise(best.fit, tg)
        share = loc["top_locations"][0]["score"] if loc["top_locations"] else 0.0
    except Exception:  # pragma: no cover - an unknown structure counts as structured
        share = 1.0
    return {**est, "structured_share": float(share), "structured": bool(share >= STRUCTURED_SHARE)}


@blas_limited
def diagnose(model: RotorModel, data: MeasuredData, effects=None, progress: bool = True) -> Diagnosis:
    """Run the whole loop on ``data`` with the library ``effects`` (default: all).

    Without std_hz the noise is first assumed (0.1 %), then estimated from the scatter of
    the best fit; when the estimate differs from the assumption by more than a factor 2
    the diagnosis is repeated with it (unless an unexplained residual is clearly
    structured: then it is not noise). The report says the noise was estimated.
    """
    t0 = time.perf_counter()
    names = list(EFFECTS) if effects is None else list(effects)
    d = _diagnose(model, data, names, progress, None, t0)
    if d.target.sigma_assumed:
        est = estimate_noise(d)
        rs = est["rel_std"]
        structured = (d.verdict == "unexplained residual" and d.localisation
                      and d.localisation["top_locations"]
                      and d.localisation["top_locations"][0]["score"] >= STRUCTURED_SHARE)
        implausible = rs is not None and rs > NOISE_MAX_REL
        # nothing explains a residual that has no structure and whose scatter is a
        # plausible noise level: then the assumed 0.1 % was merely too small, and its
        # chi-square says nothing about physics (a noise of 0.17 % judged at 0.1 % is
        # "significant" at p ~ 1e-4); judge the data at the estimated noise
        unexplained_noise = (d.verdict == "unexplained residual" and d.chosen is None
                             and rs is not None and rs > ASSUMED_REL_STD)
        rerun = (rs is not None and not structured and not implausible
                 and (unexplained_noise
                      or not NOISE_RERUN[0] <= rs / ASSUMED_REL_STD <= NOISE_RERUN[1]))
        cn = candidate_noise(d) if d.verdict == "unexplained residual" else None
        if (not rerun and cn is not None and cn["rel_std"] <= NOISE_MAX_REL
                and (cn["rel_std"] > ASSUMED_REL_STD * NOISE_RERUN[1]
                     or (cn["rel_std"] > ASSUMED_REL_STD and not cn["structured"]))):
            # the best candidate leaves a plausible noise level well above the assumed one,
            # or above it and without structure (no single location takes STRUCTURED_SHARE
            # of what it leaves): the candidates were judged at a noise too small for these
            # data (seed-47 case 7: shear deformation leaves 0.165 % of unstructured scatter,
            # true noise 0.22 %, judged at the assumed 0.1 %)
            est, rs, rerun, implausible = {**cn, "base_tuning": est}, cn["rel_std"], True, False
        if rerun:
            d = _diagnose(model, data, names, progress, rs, t0)
            est2 = estimate_noise(d)
            est = {**est, "rerun_with_rel_std": rs, "after_rerun": est2}
        d.noise["estimated"] = {**est, "rerun": bool(rerun), "structured_residual": bool(structured),
                                "implausible": bool(implausible)}
        if rs is not None:
            d.noise["source"] = (f"no std_hz in the data: noise estimated from the scatter of the "
                                 f"best fit ({100 * rs:.3g} % of frequency, {est['dof']} dof)" +
                                 ("; the diagnosis used this estimate" if rerun else
                                  f"; the diagnosis used the assumed {100 * ASSUMED_REL_STD:g} %"
                                  + (" (the residual is structured, not noise)" if structured
                                     else f" (a scatter above {100 * NOISE_MAX_REL:g} % is not "
                                          "taken for noise)" if implausible
                                     else " (the estimate agrees within a factor 2)")))
    d.timing_s = time.perf_counter() - t0
    return d


def pair_rounds(model: RotorModel, data: MeasuredData, speed: float, asm: CachedAssembler,
                max_rounds: int = 4):
    """The guarded base fit (:func:`exudyn_rotor.loop.basefit.guarded_base_fit`) as
    (target, pairing, base fit, nominal modal result, nominal pairing)."""
    return _pair_rounds(model, data, speed, asm, max_rounds=max_rounds)
