"""Judge a close-loop report against a case's hidden truth; tabulate per class.

Definitions (issue 9's targets):

* **above the noise**: every true effect moves the measured modes by a p-projected z-norm
  >= ``SNR_ABOVE`` (see :func:`generator.snr`); the effect targets count those cases
  (``effect found`` is the right verdict as soon as one effect of a pair is above).
* **right verdict**: ``effect found`` for library effects above the noise (and for the finer
  mesh with shear, whose physics is ``shear_deformation``); ``unexplained residual`` for
  out-of-library physics above the noise; ``no significant residual`` for noise only, for a
  finer Rayleigh mesh and for any effect below the noise (there ``effect found`` with the right
  effect is also right).
* **right effect(s)**: single effects and the shear mesh: the dominant claim (``chosen_effect``)
  is the true effect (a ``bearing_orthotropy`` claim for a true ``bearing_stiffness`` counts
  when it explains the data down to the noise); broken bars: ``broken_bars`` on the right side,
  position within one bar and bars lost within 0.5 bar; pairs: both true effects among the
  claimed ``effects`` (OUT.json's list when the loop writes one, else ``chosen_effect``);
  noise only / out of library / finer Rayleigh mesh: no library effect claimed.
* **down to the noise**: the RMS over the fitted modes of (f_after - f_measured) /
  sigma_true <= ``DOWN_TO_NOISE`` (1.5), sigma_true the std the generator used.
* **false claim**: a claimed library effect that is not right and does not explain the data
  down to the noise; on noise-only data every claim is false.
* Bar positions: from frequencies the mirror images beta -> -beta and beta -> beta + pi of
  the damaged group cannot be told apart (the bearings are orthotropic along y and z only), so
  the position error is the smallest circular distance, in bars, of the claimed group centre
  to any image of the true centre (``position_error_strict`` without images is kept too).
* Is the position in the data? On this rotor the frequencies depend on where the group is
  only through the bearings' weak y/z orthotropy, and shapes at a few sensors often do not
  fix it either. For every broken-bar case the grader computes, with the generator's own
  physics (``identifiability.py``, never the package), the chi2 distance between the true
  group and the nearest group of the same side, size and bar scales whose centre lies more
  than one bar from every image of the true centre: the written frequencies with the true
  sigma, plus the written shapes with the case's shape noise, the modes re-paired, p and the
  bars lost refitted (Gauss-Newton steps; an upper bound of the fully refitted distance).
  ``bars_position_distance`` < ``POSITION_CHI2`` (4, two sigma of one parameter): the
  position is not identifiable, and a broken-bars claim is right (``right_effects``) when the
  side is right, the bars lost are within 0.5 bar, and the report either states that the
  position is not determined (the loop's note "broken-bar position not determined ...") or
  claims a position within one bar. Identifiable: the strict rule above. The strict rule is
  kept for every case as ``right_effects_strict``. A run that did not store the report's
  position notes (older results.jsonl) has ``bars_position_stated_undetermined`` None,
  counted as not stated.
"""
from __future__ import annotations

import numpy as np

from .generator import SNR_ABOVE

DOWN_TO_NOISE = 1.5
POSITION_CHI2 = 4.0     # below: the broken-bar position is not identifiable from the data
IN_LIBRARY = {"bearing_stiffness", "bearing_orthotropy", "added_mass", "shear_deformation",
              "modulus_scale", "packet_bending_stiffness", "magnetic_pull", "spin_speed",
              "broken_bars"}


def claimed_effects(rep: dict) -> list[dict]:
    """[{name, choice, parameters {name: value}}] from a report (``effects`` list if any)."""
    def vals(params):
        out = {}
        for k, v in (params or {}).items():
            out[k] = v.get("value") if isinstance(v, dict) else v
        return out
    if rep.get("effects"):
        out = []
        for e in rep["effects"]:
            if isinstance(e, str):
                out.append({"name": e, "choice": {}, "parameters": {}})
                continue
            out.append({"name": e.get("name") or e.get("effect"),
                        "choice": e.get("choice") or {},
                        "parameters": vals(e.get("parameters") or e.get("effect_parameters"))})
        return out
    if rep.get("chosen_effect"):
        return [{"name": rep["chosen_effect"],
                 "choice": (rep.get("diagnostics") or {}).get("chosen_choice") or {},
                 "parameters": vals(rep.get("effect_parameters"))}]
    return []


def expected_library(truth: dict) -> list[str]:
    out = [e["name"] for e in truth["effects"] if e["name"] in IN_LIBRARY]
    for e in truth["effects"]:
        if e["name"] == "mesh_refinement" and e["shear"]:
            out.append("shear_deformation")
    return out


def _circ(d: float, n: int) -> float:
    d = d % n
    return min(d, n - d)


def bar_errors(true: dict, claim: dict, count: int) -> dict:
    """Side, position (symmetric and strict) and size errors of a broken-bars claim."""
    ch = claim.get("choice") or {}
    n_t = len(true["bars"])
    c_t = (true["bars"][0] - 1) + (n_t - 1) / 2.0             # 0-based group centre
    if "bar" not in ch:
        return {"side_ok": False, "position_error": None, "position_error_strict": None,
                "bars_lost_error": None}
    c_c = (int(ch["bar"]) - 1) + (int(ch.get("n_bars", 1)) - 1) / 2.0
    images = [c_t, -c_t, c_t + count / 2.0, -c_t + count / 2.0]
    lost = claim.get("parameters", {}).get("bars_lost")
    return {"side_ok": ch.get("side") == true["side"],
            "position_error": float(min(_circ(c_c - x, count) for x in images)),
            "position_error_strict": float(_circ(c_c - c_t, count)),
            "bars_lost_error": None if lost is None else float(lost - true["bars_lost"])}


def noise_ratio(truth: dict, result: dict) -> float | None:
    """RMS of (f_after - f_meas) / sigma_true over the fitted modes (None without modes)."""
    sig = {m["label"]: m["sigma_hz"] for m in truth["modes"]}
    z = [(pm["f_model"] - pm["f_measured"]) / sig[pm["measured"]]
         for pm in result.get("after_per_mode") or [] if pm["measured"] in sig]
    return float(np.sqrt(np.mean(np.square(z)))) if z else None


EXPECTED_PART = {"pedestal": ("bearings", "support"), "local_stiffness_loss": ("shaft",),
                 "flexible_end_rings": ("rings", "bars")}   # a substring of the reported part


def located_part(rep: dict) -> str | None:
    """The part an unexplained residual is put at: OUT.json's ``localisation`` (a dict with
    ``part`` or ``parts`` {part: score}) or, failing that, the diagnostics' one."""
    for loc in (rep.get("localisation"), (rep.get("diagnostics") or {}).get("localisation")):
        if not isinstance(loc, dict):
            continue
        if isinstance(loc.get("part"), str):
            return loc["part"]
        parts = loc.get("parts")
        if isinstance(parts, dict) and parts:
            return max(parts, key=lambda k: parts[k] if parts[k] is not None else -1)
    return None


def needs_position(truth: dict) -> bool:
    """A case whose grade depends on the broken-bar position's identifiability."""
    return truth["class"] == "broken_bars" and any(e["name"] == "broken_bars"
                                                   for e in truth["effects"])


def position_record(model, truth: dict) -> dict | None:
    """The identifiability record of a broken-bar case (cached in its work dir), else None."""
    if model is None or not needs_position(truth):
        return None
    from .identifiability import cached_position_distance
    return cached_position_distance(model, truth)


def position_stated(result: dict) -> bool | None:
    """Does the report say the broken-bar position is not determined? None when the result
    does not carry the report's position notes (a run before they were stored)."""
    diag = ((result.get("report") or {}).get("diagnostics") or {})
    if "position_notes" not in diag:
        return None
    return any("position not determined" in m for m in diag["position_notes"] or [])


def grade(truth: dict, result: dict, bar_count: int = 62, position: dict | None = None) -> dict:
    """The per-case judgement (a flat dict for the tables and the CSV). ``position``: the
    broken-bar case's identifiability record (:func:`position_record`); without it the
    strict rule judges the position."""
    cls, kind = truth["class"], truth["kind"]
    lib = expected_library(truth)
    verdict = result.get("verdict") or "error"
    claims = claimed_effects(result.get("report") or {}) if result.get("report") else []
    names = [c["name"] for c in claims]
    snrs = truth["snr_each"] or [0.0]
    above = bool(truth["effects"]) and min(snrs) >= SNR_ABOVE
    any_above = bool(truth["effects"]) and max(snrs) >= SNR_ABOVE
    if lib and any_above:
        expected = "effect found"
    elif cls == "out_of_library" and above:
        expected = "unexplained residual"
    else:
        expected = "no significant residual"
    r_noise = noise_ratio(truth, result)
    down = r_noise is not None and r_noise <= DOWN_TO_NOISE
    det = {}
    if cls == "pairs":
        right_eff = bool(lib) and all(n in names for n in lib)
    elif lib:
        dom = names[0] if names else None
        right_eff = dom == lib[0] or (lib[0] == "bearing_stiffness" and dom == "bearing_orthotropy"
                                      and down)
        if right_eff and lib[0] == "broken_bars":
            tb = next(e for e in truth["effects"] if e["name"] == "broken_bars")
            det = bar_errors(tb, claims[0], bar_count)
            size_ok = det["bars_lost_error"] is not None and abs(det["bars_lost_error"]) <= 0.5
            pos_ok = det["position_error"] is not None and det["position_error"] <= 1.0
            right_eff = det["side_ok"] and pos_ok and size_ok
    else:
        right_eff = not names
    right_strict = right_eff
    if position is not None:
        stated = position_stated(result)
        ident = position["distance"] >= POSITION_CHI2
        det.update({"position_identifiable": bool(ident),
                    "position_distance": position["distance"],
                    "position_distance_unprojected": position["distance_unprojected"],
                    "position_stated_undetermined": stated})
        if (not ident and lib and lib[0] == "broken_bars" and names and names[0] == "broken_bars"
                and "side_ok" in det):
            right_eff = bool(det["side_ok"] and size_ok and (pos_ok or stated is True))
    right_verdict = verdict == expected or (expected == "no significant residual" and lib
                                            and verdict == "effect found" and right_eff)
    if cls == "noise_only":
        false_claim = bool(names)
    else:
        false_claim = bool(names) and not right_eff and not down
    located = None
    if kind in EXPECTED_PART and verdict == "unexplained residual":
        part = located_part(result.get("report") or {})
        located = part is not None and any(x in part for x in EXPECTED_PART[kind])
    tb = next((e for e in truth["effects"] if e["name"] == "broken_bars"), None)
    return {"case": truth["case"], "class": cls, "kind": kind, "above_noise": above,
            "bars_lost_true": tb["bars_lost"] if tb else None, "located": located,
            "snr": truth["snr"], "rel_std": truth["rel_std"], "with_shapes": truth["with_shapes"],
            "with_std": truth["with_std"], "at_speed": truth["actual_speed_rpm"] != 0.0,
            "expected_verdict": expected, "verdict": verdict, "claimed": "+".join(names),
            "true_effects": "+".join(e["name"] for e in truth["effects"]),
            "right_verdict": bool(right_verdict), "right_effects": bool(right_eff),
            "right_effects_strict": bool(right_strict),
            "false_claim": bool(false_claim), "after_over_noise": r_noise,
            "error_before_pct": result.get("error_before"), "error_after_pct": result.get("error_after"),
            "time_s": result.get("time_s"), "cpu_s": result.get("cpu_s"), "n_modes": truth["n_modes_written"],
            "error": result.get("error"), **{f"bars_{k}": v for k, v in det.items()}}


# --------------------------------------------------------------------------- tables
def _pct(xs):
    xs = list(xs)
    return f"{100.0 * np.mean(xs):5.1f}" if xs else "   - "


def _med(xs, fmt="{:.3f}"):
    xs = [x for x in xs if x is not None]
    return fmt.format(float(np.median(xs))) if xs else "-"


def table(rows: list[dict], key: str = "class") -> str:
    """Markdown table per ``key`` (class or kind)."""
    groups = {}
    for r in rows:
        groups.setdefault(r[key], []).append(r)
    head = (f"| {key} | cases | above noise | right verdict % | right effect(s) % (above noise) "
            "| false claims | error before % (med) | error after % (med) | after/noise (med) "
            "| wall s (med / max) | cpu s (med) |")
    out = [head, "|" + "---|" * 11]
    for g, rs in groups.items():
        lib_class = rs[0]["class"] in ("single", "broken_bars", "pairs")
        targets = [r for r in rs if r["above_noise"]] if lib_class else rs
        t = [r["time_s"] for r in rs if r["time_s"] is not None]
        out.append(
            f"| {g} | {len(rs)} | {sum(r['above_noise'] for r in rs)} | "
            f"{_pct(r['right_verdict'] for r in rs)} | {_pct(r['right_effects'] for r in targets)} | "
            f"{sum(r['false_claim'] for r in rs)} | {_med([r['error_before_pct'] for r in rs])} | "
            f"{_med([r['error_after_pct'] for r in rs])} | {_med([r['after_over_noise'] for r in rs], '{:.2f}')} | "
            f"{_med(t, '{:.1f}')} / {max(t) if t else float('nan'):.1f} | "
            f"{_med([r.get('cpu_s') for r in rs], '{:.1f}')} |")
    return "\n".join(out)


def false_claim_rate(rows: list[dict]) -> tuple[int, int]:
    """(false claims, cases) over noise-only, out-of-library and finer-Rayleigh cases."""
    rs = [r for r in rows if r["class"] in ("noise_only", "out_of_library")
          or r["kind"] == "fine_rayleigh"]
    return sum(r["false_claim"] for r in rs), len(rs)


def _flag_groups(rows):
    for r in rows:
        yield ("shapes" if r["with_shapes"] else "frequencies only",
               "std_hz given" if r["with_std"] else "no std_hz",
               "at speed" if r["at_speed"] else "standstill", r)


def condition_table(rows: list[dict]) -> str:
    """Right effect(s) % of the library cases above the noise, by data condition."""
    lib = [r for r in rows if r["class"] in ("single", "broken_bars", "pairs") and r["above_noise"]]
    out = ["| condition | library cases above noise | right verdict % | right effect(s) % |",
           "|---|---|---|---|"]
    for j, name in enumerate(("shapes", "std", "speed")):
        groups = {}
        for g in _flag_groups(lib):
            groups.setdefault(g[j], []).append(g[3])
        for k, rs in sorted(groups.items()):
            out.append(f"| {k} | {len(rs)} | {_pct(r['right_verdict'] for r in rs)} | "
                       f"{_pct(r['right_effects'] for r in rs)} |")
    return "\n".join(out)


def bars_table(rows: list[dict]) -> str:
    """Broken-bar cases by bars lost: above noise, detected (broken_bars claimed), right by
    the strict rule, positions identifiable from the data, right by the identifiability-aware
    rule (the grade); then both rates over the cases above the noise."""
    rs = [r for r in rows if r["class"] == "broken_bars"]
    out = ["| bars lost | cases | above noise | broken_bars claimed | right strict (side, "
           "position, size) | position identifiable | right (identifiability-aware) |",
           "|---|---|---|---|---|---|---|"]
    for lo, hi in ((0.0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 4.0)):
        g = [r for r in rs if lo <= r["bars_lost_true"] < hi]
        if g:
            idf = [r.get("bars_position_identifiable") for r in g]
            out.append(f"| {lo:g}-{hi:g} | {len(g)} | {sum(r['above_noise'] for r in g)} | "
                       f"{sum('broken_bars' in r['claimed'].split('+') for r in g)} | "
                       f"{sum(r['right_effects_strict'] for r in g)} | "
                       f"{sum(x is True for x in idf) if any(x is not None for x in idf) else '-'} | "
                       f"{sum(r['right_effects'] for r in g)} |")
    above = [r for r in rs if r["above_noise"]]
    if above:
        n_id = sum(r.get("bars_position_identifiable") is True for r in above)
        unk = sum(r.get("bars_position_identifiable") is False
                  and r.get("bars_position_stated_undetermined") is None for r in above)
        out += ["", f"broken bars above the noise: right effects strict {_pct(r['right_effects_strict'] for r in above).strip()} %, "
                f"identifiability-aware {_pct(r['right_effects'] for r in above).strip()} % "
                f"({len(above)} cases; position identifiable in {n_id}"
                + (f"; {unk} unidentifiable without the report's position note stored, counted "
                   "as not stated" if unk else "") + ")"]
    return "\n".join(out)


def located_table(rows: list[dict]) -> str:
    """Out-of-library cases called unexplained: is the residual put at the right part?"""
    out = ["| kind | unexplained | located at the right part |", "|---|---|---|"]
    for kind, parts in EXPECTED_PART.items():
        g = [r for r in rows if r["kind"] == kind and r["located"] is not None]
        if g:
            out.append(f"| {kind} (-> {' or '.join(parts)}) | {len(g)} | "
                       f"{sum(r['located'] for r in g)} |")
    return "\n".join(out)
