"""``broken_bars``: stiffness loss of one or more adjacent end bars at one angular position.

Cracked or broken bar-to-ring joints are the cage's typical fatigue damage. A group of
``n_bars`` adjacent bars starting at bar ``bar`` on one ``side`` loses, in total,
``bars_lost`` bars' worth of stiffness, spread evenly: each affected bar keeps
``1 - bars_lost / n_bars`` of its stiffness (``end_bars.sides[i].scale[j] *= ...``;
bars_lost = n_bars means every joint of the group is fully broken). The frequencies
depend mainly on the total, so ``bars_lost`` is the identifiable quantity and
``n_bars`` only says how it is spread. This breaks the cage's cyclic symmetry: the ring modes' repeated
pairs split, and the split pair's orientation follows the damaged bars' angle.

Discrete choices: side and group size (1 or 4 bars) are screened at two angles, and a
local search changes the group size by one (1..4) while that fits better. The position is
then placed by :meth:`BrokenBars.place`: every start bar of the fitted side is scanned with
the fitted bars lost and p (:func:`exudyn_rotor.loop.cage.scan_positions`: frequencies and,
where measured, shapes). The frequencies hardly depend on the group's angle (and not at all
between its images beta -> -beta, beta + pi); the orientation of split pairs in measured
shapes does. The claimed position is the centre of the equally good positions, and the
note says whether the data determined it.
Parameter: ``bars_lost`` [bars], fitted linearly, bounds 0 .. n_bars.
"""
from __future__ import annotations

import numpy as np

from ..cage import POSITION_TOL, fold, group_sizes, scan_positions
from .base import Effect, Param, register

GROUP_SIZES = (1, 4)     # adjacent bars in the damaged group (screening)
MAX_GROUP = 4            # largest group of the local search
HELD_STD = 1e-3          # prior std (ln p) of a tuning parameter held at the model's value
AT_BOUND = 1e-3         # bars_lost within this of n_bars: the group is too small
HELD_DCHI2 = 9.0         # a held refit this much worse in frequencies (3 sigma) is not used


def held_sentence(fitted, held_scan, held: list, values: dict) -> str:
    """The note on a scan done with unidentified tuning parameters held at their prior:
    where the scan at the fitted values puts the group, and whether that is elsewhere."""
    cnt, off = held_scan.count, held_scan.offset
    a = float(fold(held_scan.centre[held_scan.chosen], cnt, off))
    b = float(fold(fitted.centre[fitted.chosen], cnt, off))
    vals = ", ".join(f"{k} = {values[k]:.3g}" for k in held)
    head = (f"{' and '.join(held)} not identified by the data: the position is scanned with "
            f"{'them' if len(held) > 1 else 'it'} held at the model's value")
    if abs(a - b) <= POSITION_TOL + 1e-9:
        return f"{head} (the fitted {vals} give the same position)"
    return (f"{head}; the fitted {vals} would put the group centre at bar "
            f"{fitted.centre[fitted.chosen] + 1:g} (folded {b + 1:g} vs {a + 1:g}): the position "
            f"rests on parameters the data do not determine")


def affected_bars(count: int, bar: int, n_bars: int) -> list[int]:
    """0-based indices of ``n_bars`` adjacent bars starting at 1-based ``bar``."""
    return [(bar - 1 + j) % count for j in range(n_bars)]


@register
class BrokenBars(Effect):
    name = "broken_bars"
    description = "stiffness loss of n adjacent end bars at one angle, on one side"
    parametric = True

    def features(self, model, values, choice, p):
        b, p3 = values["bars_lost"], float(p[2])
        return [b / p3, b * p3 ** -2, b * p3 ** -3]

    def applicable(self, model):
        return model.end_bars is not None

    def choices(self, model):
        # the position is placed afterwards by a scan of every bar (place); two angles an
        # eighth of a turn apart (along and between the bearings' axes) as screening starts
        eb = model.end_bars
        pos = (1, 1 + int(round(eb.count / 8)))
        return [{"side": s.side, "bar": b, "n_bars": n}
                for s in eb.sides for n in GROUP_SIZES for b in pos]

    def params(self, model, choice=None):
        n = int((choice or {}).get("n_bars", 1))
        return [Param("bars_lost", "bars", 0.0, 0.0, float(n), log=False, scale=1.0,
                      prior_std=3.0, description="bar stiffness lost in the group, in bars")]

    def start_values(self, model, choice):
        return {"bars_lost": 0.1}

    def refine_choices(self, model, choice):
        b, n, sd = int(choice["bar"]), int(choice["n_bars"]), choice["side"]
        return [{"side": sd, "bar": b, "n_bars": m} for m in (n - 1, n + 1) if 1 <= m <= MAX_GROUP]

    def same_place(self, model, a, b):
        """Same side and group centres within two bars of each other."""
        if a.get("side") != b.get("side"):
            return False
        cnt = model.end_bars.count
        ca = int(a["bar"]) + 0.5 * (int(a["n_bars"]) - 1)
        cb = int(b["bar"]) + 0.5 * (int(b["n_bars"]) - 1)
        d = abs(ca - cb) % cnt
        return min(d, cnt - d) <= 2.0

    def place(self, model, target, fit, asm=None, use=None, problem=None):
        """(choice, notes): the fitted group moved to the start bar the data prefer (every
        position of its side scanned with the fitted bars lost and p, loop/cage.py).

        Tuning parameters the fit could not identify (the armature torsion couplings p1, p2
        are collinear in the frequencies; the fit leaves them wherever the noise puts them)
        turn the split pairs' shapes and so move the scan's best position: the scan is then
        done at a refit with those held at the model's values (their prior), and the note
        says where the fitted values would have put the group (position not determined when
        that lies more than ``POSITION_TOL`` away). ``problem(choice)``: the caller's fit
        problem of this effect at a choice (loop.updating.Problem; without it no refit)."""
        v = dict(zip(fit.names, fit.values))
        ch = fit.choice
        if "bars_lost" not in v or v["bars_lost"] <= 0.0 or not ch.get("side"):
            return dict(ch), []
        sc = self._scan(model, target, fit, asm, use)
        pin, held = self._held_fit(fit, problem) if problem is not None else (None, [])
        if pin is None:
            return {**ch, "bar": sc.chosen_bar, "n_bars": sc.chosen_n}, [sc.sentence()]
        sp = self._scan(model, target, pin, asm, use)
        sp.caveat = held_sentence(sc, sp, held, v)
        if sp.caveat and "would" in sp.caveat:
            sp.determined = False
        return {**ch, "bar": sp.chosen_bar, "n_bars": sp.chosen_n}, [sp.sentence()]

    def _scan(self, model, target, fit, asm, use):
        v = dict(zip(fit.names, fit.values))
        p = [v.get(k, model.p[i]) for i, k in enumerate(("p1", "p2", "p3"))]
        ch = fit.choice
        n, b = int(ch["n_bars"]), float(v["bars_lost"])
        # a loss at its bound (every bar of the group fully broken) asks for a larger group
        need = n + 0.5 if b >= n - AT_BOUND and n < MAX_GROUP else b
        return scan_positions(model, target, ch["side"], group_sizes(need, n, MAX_GROUP),
                              b, p, fit.indices, fit.state.speed_rpm, asm, use=use)

    def _held_fit(self, fit, problem):
        """(refit, names): the fit redone with the base tuning parameters it did not identify
        held at their prior (the model's values); (None, []) when all were identified or the
        refit lost its modes."""
        held = [i for i, nm in enumerate(fit.names) if nm in ("p1", "p2", "p3") and not fit.identified[i]]
        if not held:
            return None, []
        pb = problem(fit.choice)
        th0 = np.array(fit.theta, float)
        for i in held:
            pb.prior_std[i] = HELD_STD
            th0[i] = pb.theta_prior[i]
        r = pb.fit(max_iter=40, theta0=th0)
        vr = dict(zip(r.names, r.values))
        if not np.isfinite(r.chi2) or vr.get("bars_lost", 0.0) <= 0.0 or r.chi2 > fit.chi2 + HELD_DCHI2:
            return None, []
        return r, [fit.names[i] for i in held]

    def describe_choice(self, choice):
        return f"{choice.get('side')} side, bars from {choice.get('bar')} ({choice.get('n_bars')} bars)"

    def _modify(self, model, values, choice):
        eb = model.end_bars
        side = choice.get("side", eb.sides[0].side)
        s = next(x for x in eb.sides if x.side == side)
        idx = affected_bars(eb.count, int(choice.get("bar", 1)), int(choice.get("n_bars", 1)))
        s.scale = np.array(s.scale, float)
        n = len(idx)
        s.scale[idx] *= max(1.0 - values["bars_lost"] / n, 0.0)
