"""Candidate effects: single fits, forward selection of several effects, ambiguity (issue 9).

* :func:`fit_effect` screens every discrete choice of one library effect with a short fit,
  refines the best ``N_REFINE`` choices, then hill-climbs over the effect's neighbouring
  choices (:meth:`Effect.refine_choices`, e.g. the next bar position or group size of a
  broken-bar group) while that lowers chi-square.
* :func:`add_effect` is one forward-selection step: on top of an accepted model (the base
  tuning p plus the effects chosen so far) every other effect and discrete choice is
  screened *linearised* (one Gauss-Newton step of the joint problem from the current
  values and the effect's start values: predicted chi-square), and the best
  ``N_ADD_REFINE`` are fitted jointly (all parameters free).
* :func:`repair_candidates` re-pairs candidates whose residual is not yet noise: a large
  effect (a bearing at 40 % of its stiffness, 10 kg at a bearing) moves modes past the base
  tuning's pairs, so the fit on those pairs stops near the nominal values or at the wrong
  discrete choice. Designs over the effect's parameters (and, for the best candidates,
  over every discrete choice) are scored on ALL measured modes without pairs (robust
  assignment), and ICP re-pairing starts from the best design points.
* :func:`accept` applies the same tests to a single effect and to an added one: BIC lower
  by more than ``DBIC_MIN``, a lower hold-out error, an identified parameter of the new
  effect.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2 as chi2_dist
from scipy.stats import norm

from ..model.schema import RotorModel
from .basefit import repaired_fit
from .effects import EFFECTS, get_effect
from .sensitivity import CachedAssembler
from .updating import FitResult, Problem, Target

DBIC_MIN = 10.0      # "very strong" evidence (Kass & Raftery)
N_REFINE = 2         # discrete choices refined per effect after screening
SCREEN_ITER = 12     # LM iterations per discrete choice in the screening (4 missed large effects)
N_ADD_REFINE = 3     # added-effect choices fitted jointly after the linearised screening
MAX_HILL = 12        # hill-climbing steps over neighbouring discrete choices
ALPHA_FIT = 0.001    # a fit's residual must not be significant at this level


def residual_tests(z: np.ndarray, k: int) -> dict:
    """chi2, its p-value (n - k dof), max |z| and its Sidak-corrected p-value."""
    z = np.asarray(z, float)
    n = len(z)
    c = float(z @ z)
    dof = n - k
    zmax = float(np.max(np.abs(z))) if n else 0.0
    p_one = 2.0 * norm.sf(zmax)
    p_max = float(1.0 - (1.0 - p_one) ** n) if n else 1.0
    if dof < 1:
        # as many parameters as modes: the chi2 test has no degrees of freedom, but a fit
        # that still misses a mode by many std did not reproduce the data (a nonlinear,
        # bounded fit need not reach every residual): only the max |z| test is left, and it
        # decides both (was: both passed by default, so an effect that left z = 65 was found)
        return {"chi2": c, "dof": dof, "p_chi2": p_max, "max_abs_z": zmax, "p_max": p_max,
                "note": "no degrees of freedom left: only the largest residual can be tested"}
    return {"chi2": c, "dof": dof, "p_chi2": float(chi2_dist.sf(c, dof)), "max_abs_z": zmax,
            "p_max": p_max}


def bic(fit: FitResult) -> float:
    return float(fit.chi2 + fit.k * np.log(max(fit.n, 1)))


#: (bars) leverage from which a mode is not held out (it alone determines a parameter)
LEVERAGE_MAX = 0.95


def holdout(target: Target, fit: FitResult) -> tuple[float, np.ndarray]:
    """Leave-one-out prediction of every fitted mode from a fit to all the others.

    Linearised (PRESS): the prediction error of mode i when it is left out of the fit is
    z_i / (1 - h_ii), h the leverages of the converged regularised fit. A mode with
    leverage >= ``LEVERAGE_MAX`` alone pins a parameter (one torsion mode and p3 under a
    broken-bar candidate): it cannot be predicted from the others, so it is not held out
    and counts with its fitted residual z_i. Returns (chi2 of the left-out predictions,
    predicted frequencies [Hz]).
    """
    z = np.nan_to_num(fit.loo_z)
    h = getattr(fit, "leverage", np.zeros(0))
    if len(h) == len(z):
        fitted = np.nan_to_num((fit.f_model - target.f_meas) / target.sigma)
        z = np.where(np.nan_to_num(h) >= LEVERAGE_MAX, fitted, z)
    pred = target.f_meas + z * target.sigma
    return float(z @ z), pred


@dataclass
class Candidate:
    """A fitted explanation: the base tuning p plus one or more effects (``fit.effects``)."""

    name: str
    choice: dict
    fit: FitResult
    bic: float
    explained_fraction: float
    tests: dict
    screened: list = field(default_factory=list)
    holdout_chi2: float | None = None
    holdout_pred: np.ndarray | None = None
    alternatives: list = field(default_factory=list)   # other choices that fit as well
    notes: list = field(default_factory=list)
    #: the pairs this candidate was fitted on when re-pairing changed them (same measured
    #: modes in the same order as the diagnosis' target); None = the diagnosis' target
    target: Target | None = None

    @property
    def effects(self) -> list:
        return list(self.fit.effects) or [(self.name, self.choice)]

    def effect_parameters(self, name: str | None = None) -> dict:
        """Parameters of effect ``name`` (default: this candidate's own, the dominant one)."""
        name = self.name if name is None else name
        ch = dict(self.effects).get(name, self.choice)
        pd = self.fit.parameters_dict()
        eff = [p.name for p in get_effect(name).params(self.fit.model, ch)] \
            if name in EFFECTS else []
        return {k: v for k, v in pd.items() if k in eff}

    def base_parameters(self) -> dict:
        pd = self.fit.parameters_dict()
        return {k: v for k, v in pd.items() if k in ("p1", "p2", "p3")}

    def ok_fit(self) -> bool:
        return self.tests["p_chi2"] >= ALPHA_FIT and self.tests["p_max"] >= ALPHA_FIT


def make_candidate(target: Target, fit: FitResult, chi2_base: float, use=None,
                   **kw) -> Candidate:
    m = np.ones(target.n, bool) if use is None else use
    name, choice = fit.effects[0] if fit.effects else (fit.effect, fit.choice)
    c = Candidate(name=name, choice=dict(choice), fit=fit, bic=bic(fit),
                  explained_fraction=float(1.0 - fit.chi2 / chi2_base) if chi2_base > 0 else 0.0,
                  tests=residual_tests(((fit.f_model - target.f_meas) / target.sigma)[m], fit.k),
                  **kw)
    c.holdout_chi2, c.holdout_pred = holdout(target, fit)
    return c


# ---------------------------------------------------------------------------
# one effect
# ---------------------------------------------------------------------------
def _hill_climb(model, target, eff, best: FitResult, asm, use, tried: dict) -> FitResult:
    for _ in range(MAX_HILL):
        improved = False
        for ch in eff.refine_choices(model, best.choice):
            key = repr(sorted(ch.items()))
            if key in tried:
                continue
            pb = Problem(model, target, eff, ch, asm, use=use)
            r = pb.fit(max_iter=SCREEN_ITER, theta0=best.theta)
            tried[key] = r
            if r.chi2 < best.chi2 - 1e-6:
                best, improved = r, True
        if not improved:
            break
    return best


def fit_effect(model: RotorModel, target: Target, name: str, base_fit: FitResult,
               asm: CachedAssembler, use=None, data=None, start_fit: FitResult | None = None
               ) -> Candidate:
    """Screen every discrete choice of effect ``name``, refine the best, return the best.

    ``start_fit``: the p to start from (default ``base_fit``'s); the nominal p is always
    tried as a second start for the best choice.
    """
    eff = get_effect(name)
    sf = start_fit or base_fit
    start_p = {nm: v for nm, v in zip(sf.names, sf.values)}
    scr = []
    choices = eff.choices(model)
    for ch in choices:
        pb = Problem(model, target, eff, ch, asm, use=use, start=start_p)
        r = pb.fit(max_iter=SCREEN_ITER if len(choices) > 1 else 40)
        scr.append((r.chi2, ch, pb, r))
    scr.sort(key=lambda t: t[0])
    best = None
    refined = []
    tried = {repr(sorted(ch.items())): r for _, ch, _, r in scr}
    for j, (c2, ch, pb, r) in enumerate(scr[:N_REFINE] if len(choices) > 1 else scr[:1]):
        rr = pb.fit(max_iter=40, theta0=r.theta) if len(choices) > 1 else r
        if j == 0:
            # second start for the best choice: the nominal p (the base fit's p may be
            # distorted by the very effect that is missing)
            rn = Problem(model, target, eff, ch, asm, use=use).fit(max_iter=40)
            if rn.chi2 < rr.chi2:
                rr = rn
        refined.append(rr)
        tried[repr(sorted(ch.items()))] = rr
        if best is None or rr.chi2 < best.chi2:
            best = rr
    hb = _hill_climb(model, target, eff, best, asm, use, tried)
    if hb is not best:
        best = Problem(model, target, eff, hb.choice, asm, use=use).fit(max_iter=40, theta0=hb.theta)
        refined.append(best)
    # (bars) an effect that places its discrete choice by a scan of its own (broken bars:
    # every bar position, loop/cage.py) moves the best fit there and refits
    place_notes = []
    if hasattr(eff, "place"):
        ch, place_notes = eff.place(model, target, best, asm, use=use,
                                    problem=lambda c: Problem(model, target, eff, c, asm, use=use))
        if ch != best.choice:
            pb = Problem(model, target, eff, ch, asm, use=use)
            r = pb.fit(max_iter=40, theta0=best.theta)
            if r.chi2 > best.chi2 + 4.0:    # the refit lost its modes: the nominal p as a second start
                rn = pb.fit(max_iter=40)
                r = rn if rn.chi2 < r.chi2 else r
            best = r
            tried[repr(sorted(ch.items()))] = best
    # other choices that fit as well (within 4 in chi-square: 2 sigma): ambiguity
    alts = []
    for key, r in tried.items():
        if r is best or eff.same_place(model, r.choice, best.choice):
            continue
        if r.chi2 <= best.chi2 + 4.0:
            alts.append({"choice": r.choice, "chi2": float(r.chi2),
                         "parameters": {k: float(v) for k, v in zip(r.names, r.values)
                                        if k not in ("p1", "p2", "p3")}})
    alts.sort(key=lambda a: a["chi2"])
    cand = make_candidate(target, best, base_fit.chi2, use=use,
                          screened=[{"choice": ch, "chi2": float(c2)} for c2, ch, _, _ in scr],
                          alternatives=alts[:8])
    note = eff.choice_note(model, best.choice, [(r.choice, r.chi2) for r in tried.values()],
                           best.chi2) if hasattr(eff, "choice_note") else None
    if note:
        cand.notes.append(note)
    cand.notes += place_notes
    return cand


N_REPAIR = 2         # best candidates (by BIC) whose pairs are re-checked by ICP
N_REPAIR_DESIGN = 3  # further (effect, choice) options re-paired, best design cost first
REPAIR_P_MAX = 0.6   # |ln p - ln p_model| a re-paired fit may reach (2 x basefit.SEARCH_HALF_WIDTH)
N_CHOICE_EFFECTS = 2  # candidates (best design cost) whose other discrete choices are designed


def _fits_noise(target: Target, fit: FitResult) -> bool:
    t = residual_tests((fit.f_model - target.f_meas) / target.sigma, fit.k)
    return t["p_chi2"] >= ALPHA_FIT and t["p_max"] >= ALPHA_FIT


EFFECT_DESIGN = 32   # Sobol points over the effect's own parameters (re-pairing starts)
EFFECT_STARTS = 2    # best design points added as ICP starts


def _design(pb: Problem, fit: FitResult, space, heads: str = "both") -> list:
    """[(robust assignment cost, theta)] of a Sobol design over the effect parameters
    (within one prior standard deviation of their nominal values, inside the bounds; p at
    the fit's and at the nominal values, ``heads`` = 'both' or 'nominal'), cost on all
    measured modes at the widest noise floor of the candidates' ICP, best first."""
    from scipy.stats import qmc

    from .basefit import CAND_ANNEAL
    nb = len(pb.base_params)
    ne = len(pb.theta_prior) - nb
    if space is None or ne < 1:
        return []
    lo = np.maximum(pb.lo[nb:], pb.theta_prior[nb:] - pb.prior_std[nb:])
    hi = np.minimum(pb.hi[nb:], pb.theta_prior[nb:] + pb.prior_std[nb:])
    u = qmc.Sobol(d=ne, scramble=True, seed=20261216).random(EFFECT_DESIGN)
    scr = []
    p_heads = [pb.theta_prior[:nb]] if heads == "nominal" else \
        [np.asarray(fit.theta[:nb], float), pb.theta_prior[:nb]]
    for p_head in p_heads:
        for row in u:
            t = np.r_[p_head, lo + row * (hi - lo)]
            try:
                scr.append((space.assign(t, CAND_ANNEAL[0])[0].total, len(scr), t))
            except (ValueError, np.linalg.LinAlgError):
                continue
    scr.sort(key=lambda q: (q[0], q[1]))
    return [(c, t) for c, _, t in scr]


def _starts(pb: Problem, fit: FitResult, design=()) -> list:
    """ICP starts besides the fit: the nominal p with the fit's effect values, and the best
    ``EFFECT_STARTS`` points of a :func:`_design` (a fit started from pairs that a large
    effect has scrambled stops near the nominal values, e.g. a bearing scale 0.95 where the
    truth is 0.4; the design reaches the far values)."""
    nb = len(pb.base_params)
    a = np.array(fit.theta, float)
    a[:nb] = pb.theta_prior[:nb]
    return [a] + [t for _, t in list(design)[:EFFECT_STARTS]]


def _space(model, data, target: Target, pb: Problem, asm):
    """basefit.SearchSpace of ``pb`` on all measured modes (None without parametric
    matrices: then no design is screened)."""
    from .basefit import SearchSpace
    if data is None or pb.parametric_matrices() is None:
        return None
    return SearchSpace(model, data, target.speed_rpm, asm, problem=pb,
                       sigma_of=dict(zip(target.labels, target.sigma)))


def _own_option(model, target, c: Candidate, asm, data) -> tuple:
    """(effects, design) of candidate ``c`` at its own discrete choice."""
    effs = [(get_effect(n), ch) for n, ch in c.effects]
    pb = Problem(model, target, effects=effs, assembler=asm)
    return effs, _design(pb, c.fit, _space(model, data, target, pb, asm))


def _other_choices(model, target, c: Candidate, asm, data) -> list:
    """(effects, design) at every other discrete choice of a single effect with several
    (not placed by a scan of its own), designs at the nominal p: the screening ranked the
    choices on the base tuning's pairs, which a large effect scrambles (an added mass at
    node 3 looked best at node 5)."""
    opts = []
    if len(c.effects) != 1:
        return opts
    eff = get_effect(c.name)
    choices = eff.choices(model)
    if len(choices) < 2 or hasattr(eff, "place"):
        return opts
    for ch in choices:
        if ch == c.choice:
            continue
        pb = Problem(model, target, effects=[(eff, ch)], assembler=asm)
        des = _design(pb, c.fit, _space(model, data, target, pb, asm), heads="nominal")
        if des:
            opts.append(([(eff, ch)], des))
    return opts


def effect_identified(fit: FitResult, names) -> bool:
    """Whether the data identify the effect whose parameters are ``names`` in ``fit``: one
    of them is identified, or every one is constrained by the data and its only flaw is a
    collinearity with the effect's own other parameters (no weak direction, not at a bound,
    posterior std below half the prior std). The data then fix the effect's combination
    and only its split is open: an added mass near a shaft end acts on the lateral modes
    through its mass and its diametral inertia alike (seed-501 case 120: 14 kg at node 1,
    chi2 3442 -> 8, mass and radius of gyration correlated by 0.98, so neither was
    'identified' and the effect was rejected)."""
    from .updating import CORR_MAX
    idx = [fit.names.index(n) for n in names if n in fit.names]
    if any(fit.identified[i] for i in idx):
        return True
    if len(idx) < 2:
        return False
    corr = np.asarray(fit.correlation, float)
    for i in idx:
        if not str(fit.flags[i]).startswith("collinear with"):
            return False
        partners = {j for j in range(len(fit.names)) if j != i and abs(corr[i, j]) > CORR_MAX}
        if not partners <= set(idx):
            return False
    return True


def _identified(c: Candidate) -> bool:
    return effect_identified(c.fit, list(c.effect_parameters(c.effects[-1][0])))


def _p_plausible(model, pb: Problem, fit: FitResult) -> bool:
    """A re-paired fit keeps p within ``REPAIR_P_MAX`` (in ln p) of the model's p: twice the
    half-width the base fit's global search explores; beyond it p absorbs the effect."""
    nb = len(pb.base_params)
    if nb == 0:
        return True
    lp = np.log(np.asarray(fit.values[:nb], float) / np.asarray(model.p, float)[:nb])
    return bool(np.all(np.abs(lp) <= REPAIR_P_MAX))


def repair_candidates(model: RotorModel, target: Target, cands: list, base_fit: FitResult,
                      asm: CachedAssembler, data, top: int = N_REPAIR,
                      by_design: int = N_REPAIR_DESIGN) -> list:
    """Re-pairing (issue 9 item 2): an effect that moves modes a lot may need other pairs
    than the base tuning's. Every candidate whose residual is not yet within the noise
    gets a design over its effect parameters at its own discrete choice and at every other
    choice of the best candidates (:func:`_other_choices`), scored by the robust assignment cost of ALL measured
    modes (no pairs assumed). Re-paired by ICP (basefit.repaired_fit, from the fit, the
    nominal p with the fitted effect values and the best design points, :func:`_starts`)
    are the ``top`` candidates by BIC at their own choice and the ``by_design`` options
    (effect, choice) with the lowest design cost. A re-paired fit with a lower chi-square
    than the candidate's, p within ``REPAIR_P_MAX`` of the model's and, at another discrete
    choice, a residual within the noise (a second effect may be missing: then the lowest
    single-effect chi-square does not tell the choice) replaces its fit (it keeps its own pairs in
    ``Candidate.target``). Returns the candidates sorted by BIC again."""
    out = list(cands)
    if data is None:
        return out
    jobs = []
    for k, c in enumerate(out):
        if not c.ok_fit():
            effs, des = _own_option(model, target, c, asm, data)
            jobs.append((des[0][0] if des else np.inf, len(jobs), k, effs, des, k < top))
    # other discrete choices only for the best candidates by BIC and by design cost (time)
    by_cost = sorted(jobs, key=lambda q: (q[0], q[1]))[:N_CHOICE_EFFECTS]
    for k in sorted({jb[2] for jb in jobs if jb[5]} | {jb[2] for jb in by_cost}):
        for effs, des in _other_choices(model, target, out[k], asm, data):
            jobs.append((des[0][0], len(jobs), k, effs, des, False))
    run = [jb for jb in jobs if jb[5]] + sorted(
        (jb for jb in jobs if not jb[5]), key=lambda q: (q[0], q[1]))[:by_design]
    best = {}
    # the top candidates by BIC are re-paired from their own fit alone too (the design
    # start may reach a lower chi-square that identifies nothing while a second effect is
    # missing)
    run = [(a, b, k, effs, (), t) for a, b, k, effs, des, t in run if t] + run
    for _, _, k, effs, des, _ in run:
        c = out[k]
        bar = best[k][0] if k in best else c.fit
        pb = Problem(model, target, effects=effs, assembler=asm)
        try:
            rep = repaired_fit(model, data, target, effs, bar, asm, starts=_starts(pb, bar, des))
        except (ValueError, np.linalg.LinAlgError):
            rep = None
        if rep is not None and not _p_plausible(model, pb, rep[0]):
            rep = None     # p absorbing the effect (e.g. a bar length ratio p3 = 0.2)
        if rep is not None and [ch for _, ch in effs] != [ch for _, ch in c.effects] \
                and not _fits_noise(rep[1], rep[0]):
            rep = None     # another discrete choice only when it explains the data to the noise
        if rep is not None and _identified(c):
            tc = make_candidate(rep[1], rep[0], base_fit.chi2)
            if not _identified(tc) and not tc.ok_fit():
                rep = None     # not an identified effect traded for a lower chi2 alone
        if rep is not None and (k not in best or rep[0].chi2 < best[k][0].chi2):
            best[k] = rep
    for k, (fit, own) in best.items():
        c = out[k]
        nc = make_candidate(own, fit, base_fit.chi2, screened=c.screened,
                            alternatives=c.alternatives, notes=list(c.notes))
        nc.target = own
        moved = "" if nc.choice == c.choice else (
            f" ({get_effect(c.name).describe_choice(nc.choice)} instead of "
            f"{get_effect(c.name).describe_choice(c.choice)} on the base tuning's pairs)")
        nc.notes.append(f"{nc.name}: re-paired at the fitted model (the effect moves modes past "
                        f"the base tuning's pairs){moved}")
        out[k] = nc
    out.sort(key=lambda c: c.bic)
    return out


# ---------------------------------------------------------------------------
# tests and forward selection
# ---------------------------------------------------------------------------
def accept(new: Candidate, current_fit: FitResult, current_holdout: float,
           added: str) -> tuple[bool, list[str]]:
    """Tests for accepting ``new`` over the current model (BIC, hold-out, identified)."""
    dbic = bic(current_fit) - new.bic
    ok_bic = dbic > DBIC_MIN
    ok_hold = new.holdout_chi2 is not None and new.holdout_chi2 < current_holdout
    ok_id = effect_identified(new.fit, list(new.effect_parameters(added)))
    reasons = [f"{added}: BIC lower by {dbic:.1f} (need > {DBIC_MIN})",
               f"{added}: hold-out chi2 {new.holdout_chi2:.1f} vs {current_holdout:.1f}",
               f"{added}: " + ("effect parameter identified" if ok_id
                               else "no effect parameter identified")
               + ("" if not ok_id or any(v["identified"] for v in
                                         new.effect_parameters(added).values())
                  else " (its parameters are collinear with each other only: their "
                       "combination is determined, not their split)")]
    return ok_bic and ok_hold and ok_id, reasons


def _linear_screen(model, target, effects, start: dict, asm, use) -> float:
    """Predicted chi-square after one Gauss-Newton step of the joint problem."""
    pb = Problem(model, target, effects=effects, assembler=asm, use=use, start=start,
                 parametric=False)
    th = pb.theta0
    m, st, idx, fm = pb.evaluate(th, measured_pairing=True)
    J = pb.jacobian(th, m, st, idx)
    r = pb.residuals(th, fm)
    Jw = np.r_[(J / target.sigma[:, None])[pb.use], np.diag(1.0 / pb.prior_std)]
    A = Jw.T @ Jw
    g = Jw.T @ r
    try:
        step = -np.linalg.solve(A + 1e-9 * np.diag(np.maximum(np.diag(A), 1e-12)), g)
    except np.linalg.LinAlgError:
        return np.inf
    lo, hi = pb.lo, pb.hi
    step = np.clip(th + step, lo, hi) - th
    rr = r + Jw @ step
    nz = int(pb.use.sum())
    return float(rr[:nz] @ rr[:nz])


def add_effect(model: RotorModel, target: Target, current: Candidate, names, asm,
               use=None, data=None) -> list[Candidate]:
    """Candidates for one more effect on top of ``current`` (best first)."""
    have = [n for n, _ in current.effects]
    target = current.target or target
    start = {nm: v for nm, v in zip(current.fit.names, current.fit.values)}
    scored = []
    for nm in names:
        if nm in have:
            continue
        eff = get_effect(nm)
        if not eff.applicable(model):
            continue
        for ch in eff.choices(model):
            effs = [(get_effect(n), c) for n, c in current.effects] + [(eff, ch)]
            try:
                pred = _linear_screen(model, target, effs, start, asm, use)
            except ValueError:      # colliding parameter names
                continue
            scored.append((pred, nm, ch))
    scored.sort(key=lambda t: t[0])
    out = []
    seen = set()
    for pred, nm, ch in scored:
        if len(out) >= N_ADD_REFINE:
            break
        if nm in seen and len(scored) > N_ADD_REFINE:
            continue       # the best choice per effect first
        seen.add(nm)
        effs = [(get_effect(n), c) for n, c in current.effects] + [(get_effect(nm), ch)]
        pb = Problem(model, target, effects=effs, assembler=asm, use=use, start=start)
        r = pb.fit(max_iter=40)
        own = None
        if use is None and data is not None and not out and not _fits_noise(target, r):
            try:
                rep = repaired_fit(model, data, target, effs, r, asm, starts=_starts(pb, r))
            except (ValueError, np.linalg.LinAlgError):
                rep = None
            if rep is not None:
                r, own = rep
        c = make_candidate(own or target, r, current.fit.chi2, use=use)
        c.target = own or (target if current.target is not None else None)
        c.notes.append(f"added {nm} ({get_effect(nm).describe_choice(ch)}), linearised "
                       f"screening predicted chi2 {pred:.1f}")
        out.append(c)
    out.sort(key=lambda c: c.bic)
    return out
