"""The close-the-loop report: JSON (exact keys of issue 5), Markdown summary, PNG (step 5).

JSON keys: ``verdict``, ``chosen_effect`` (library name or null; the dominant one when
several effects were found), ``effect_parameters`` (of the chosen effect: value, std, 95 %
interval, identified flag per parameter), ``effects`` (every effect found, dominant first:
name, choice, description, parameters, RMS error after adding it), ``localisation`` (of
an unexplained residual: part, nodes, stiffness or mass, frequency_dependent, one plain
sentence; null otherwise), ``error_before`` (the model
as given) and ``error_after`` (the chosen effect plus the refitted p; the base tuning p
alone when no effect is chosen), each with ``rms_rel``, ``max_rel`` and ``per_mode``;
``holdout`` (leave-one-out errors of the modes, before = base tuning only, after = the
chosen model), ``candidates`` (ranked by BIC: name, explained_fraction, bic, parameters,
...) and ``pairs`` (model mode, measured mode, MAC). The ``diagnostics`` (noise model,
statistical tests, base-tuning parameters, localisation of an unexplained residual,
messages, timing) are written beside it as OUT.diagnostics.json.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .diagnosis import Diagnosis, error_summary


def _clean(x):
    """JSON-safe copy: numpy scalars/arrays to Python, NaN/inf to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def build_report(d: Diagnosis) -> dict:
    """The report dictionary of a :class:`~exudyn_rotor.loop.diagnosis.Diagnosis`."""
    t = d.target
    un = d.user_nodes      # every node leaves in the user's numbering (a refined mesh's mapped back)
    after_fit = d.chosen.fit if d.chosen is not None else d.base_fit
    labels_used = set(t.labels)
    mac_of = {lb: q for lb, q in zip(t.labels, t.mac)} if t.mac else {}
    bic0 = float(d.base_fit.chi2 + d.base_fit.k * np.log(max(d.base_fit.n, 1)))
    cands = []
    for rank, c in enumerate(d.candidates, start=1):
        cands.append({"rank": rank, "name": c.name, "explained_fraction": c.explained_fraction,
                      "bic": c.bic, "delta_bic_vs_base": bic0 - c.bic,
                      "parameters": c.effect_parameters(), "base_parameters": c.base_parameters(),
                      "choice": un.choice(c.choice), "chi2": c.fit.chi2, "p_value": c.tests["p_chi2"],
                      "holdout_chi2": c.holdout_chi2, "n_modes": c.fit.n, "n_parameters": c.fit.k})
    pairs = []
    for p in d.pairing.pairs:
        pairs.append({"model_mode": int(p.model_index), "measured_mode": p.measured_label,
                      "mac": p.mac, "f_model": p.f_model, "f_measured": p.f_measured,
                      "used_in_fit": p.measured_label in labels_used})
    effects = []
    if d.chosen is not None:
        from .effects import get_effect
        for i, (nm, ch) in enumerate(d.chosen.effects):
            st = d.steps[i] if i < len(d.steps) else {}
            extra = {"choice_in_refined_model": ch} if un.refined and "node" in ch else {}
            effects.append({"name": nm, "choice": un.choice(ch), **extra,
                            "description": un.text(get_effect(nm).describe_choice(ch)),
                            "parameters": d.chosen.effect_parameters(nm),
                            "rms_rel_after": st.get("rms_rel"), "chi2_after": st.get("chi2"),
                            "bic_after": st.get("bic")})
    loc = d.localisation
    rep = {
        "verdict": d.verdict,
        "chosen_effect": d.chosen.name if d.chosen is not None else None,
        "effect_parameters": d.chosen.effect_parameters() if d.chosen is not None else {},
        "effects": effects,
        "localisation": ({k: loc[k] for k in ("part", "nodes", "kind", "frequency_dependent",
                                              "sentence")} if loc else None),
        "error_before": error_summary(t, d.nominal_f, d.nominal_idx),
        "error_after": error_summary(t, after_fit.f_model, after_fit.indices),
        "holdout": d.holdout,
        "candidates": cands,
        "pairs": pairs,
        "diagnostics": {
            "model": d.model.name, "measured": str(d.data.source),
            "after_model": (" + ".join(f"{n} ({un.choice(c)})" for n, c in d.chosen.effects)
                            + " + base tuning p" if d.chosen else "base tuning p only"),
            "chosen_choice": un.choice(d.chosen.choice) if d.chosen else None,
            "noise": d.noise, "base_tuning": d.base_fit.parameters_dict(),
            "base_chi2": d.base_fit.chi2, "bic_base": bic0, "n_modes_fitted": t.n,
            "unpaired_measured": list(d.pairing.unpaired_measured),
            "paired_not_fitted": [p.measured_label for p in d.pairing.pairs
                                  if p.measured_label not in labels_used],
            "localisation": d.localisation, "messages": d.messages, "time_s": d.timing_s,
            "steps": d.steps, "alternatives": [{**a, "choice": un.choice(a["choice"])}
                                               for a in d.alternatives],
            "detectability": d.detectability, "search_skipped": d.search_skipped,
            "mesh": d.mesh,
            "mac_of_fitted_modes": mac_of,
        },
    }
    return _clean(rep)


def markdown(rep: dict) -> str:
    """A short human-readable summary of a report dictionary."""
    L = [f"# Close-the-loop report: {rep['diagnostics']['model']}", "",
         f"Measured data: `{rep['diagnostics']['measured']}`", "",
         f"**Verdict: {rep['verdict']}**" + (f" — `{rep['chosen_effect']}` "
                                             f"({rep['diagnostics']['chosen_choice']})"
                                             if rep["chosen_effect"] else ""), ""]
    if len(rep.get("effects") or []) > 1:
        L.append("Effects found (dominant first): " + "; ".join(
            f"`{e['name']}` ({e['description']}), RMS after adding it "
            f"{100 * (e['rms_rel_after'] or 0):.3f} %" for e in rep["effects"]))
        L.append("")
    if rep.get("localisation"):
        L += [f"**Where:** {rep['localisation']['sentence']}", ""]
    if rep["diagnostics"].get("search_skipped"):
        L += [f"{rep['diagnostics']['search_skipped']}.", ""]
    nz = rep["diagnostics"]["noise"]
    L.append(f"Noise model: {nz['source']}. Base-tuning residual: chi2 = "
             f"{nz['base_fit']['chi2']:.1f} for {nz['base_fit']['dof']} dof "
             f"(p = {nz['base_fit']['p_chi2']:.3g}); largest |z| = {nz['base_fit']['max_abs_z']:.2f} "
             f"(p = {nz['base_fit']['p_max']:.3g}).")
    for r in nz.get("verdict_reasons", []):
        L.append(f"- {r}")
    L += ["", "| | RMS rel. error | max rel. error |", "|---|---|---|"]
    for k, lab in (("error_before", "before (model as given)"),
                   ("error_after", f"after ({rep['diagnostics']['after_model']})")):
        e = rep[k]
        L.append(f"| {lab} | {100 * (e['rms_rel'] or 0):.3f} % | {100 * (e['max_rel'] or 0):.3f} % |")
    h = rep["holdout"]
    L.append(f"| hold-out before ({h['before_model']}) | {100 * (h['before']['rms_rel'] or 0):.3f} % | "
             f"{100 * (h['before']['max_rel'] or 0):.3f} % |")
    L.append(f"| hold-out after ({h['after_model']}) | {100 * (h['after']['rms_rel'] or 0):.3f} % | "
             f"{100 * (h['after']['max_rel'] or 0):.3f} % |")
    if rep["effect_parameters"]:
        L += ["", "## Effect parameters", "", "| parameter | value | std | 95 % interval | status |",
              "|---|---|---|---|---|"]
        for k, v in rep["effect_parameters"].items():
            L.append(f"| {k} [{v['unit']}] | {v['value']:.5g} | {v['std']:.3g} | "
                     f"{v['ci95'][0]:.5g} .. {v['ci95'][1]:.5g} | {v['note']} |")
    L += ["", "## Candidates (ranked by BIC)", "",
          "| rank | effect | explained | BIC | dBIC vs base | hold-out chi2 | choice |",
          "|---|---|---|---|---|---|---|"]
    for c in rep["candidates"]:
        L.append(f"| {c['rank']} | {c['name']} | {100 * c['explained_fraction']:.1f} % | "
                 f"{c['bic']:.1f} | {c['delta_bic_vs_base']:.1f} | "
                 f"{(c['holdout_chi2'] or 0):.1f} | {c['choice'] or '-'} |")
    loc = rep["diagnostics"].get("localisation")
    if loc:
        L += ["", "## Where the residual points", "",
              "DOF families: " + ", ".join(f"{k} {v:.2f}" for k, v in loc["families"].items()),
              "", "Parts: " + ", ".join(f"{k} {v:.2f}" for k, v in loc["parts"].items()),
              "", "Nodes: " + ", ".join(f"{k} {v:.2f}" for k, v in loc["node_scores"].items()), "",
              "| location | share of residual | relative change |", "|---|---|---|"]
        for r in loc["top_locations"]:
            L.append(f"| {r['location']} | {r['score']:.2f} | {r['change']:+.3f} |")
    for m in rep["diagnostics"]["messages"]:
        L.append(f"\nNote: {m}")
    L += ["", "## Per-mode error", "", "| measured | model | f meas [Hz] | before | after |",
          "|---|---|---|---|---|"]
    after = {p["measured"]: p for p in rep["error_after"]["per_mode"]}
    for p in rep["error_before"]["per_mode"]:
        a = after.get(p["measured"], {})
        L.append(f"| {p['measured']} | {a.get('model_mode', p['model_mode'])} | {p['f_measured']:.2f} | "
                 f"{100 * p['rel_error']:+.3f} % | {100 * a.get('rel_error', float('nan')):+.3f} % |")
    L.append(f"\nDiagnosis time {rep['diagnostics']['time_s']:.1f} s.")
    return "\n".join(L) + "\n"


def write_report(d: Diagnosis, out_json) -> dict:
    """Write OUT.json (exactly the issue's keys), OUT.diagnostics.json (noise model, tests,
    base tuning, localisation, messages, timing), OUT.md and OUT.png (per-mode error
    before/after); return the full dict (report keys + ``diagnostics``)."""
    from ..plotting.loop import plot_errors
    out = Path(out_json)
    out.parent.mkdir(parents=True, exist_ok=True)
    rep = build_report(d)
    # OUT.json holds the report keys; the diagnostics go beside it
    out.write_text(json.dumps({k: v for k, v in rep.items() if k != "diagnostics"}, indent=1),
                   encoding="utf-8")
    out.with_suffix(".diagnostics.json").write_text(json.dumps(rep["diagnostics"], indent=1),
                                                    encoding="utf-8")
    out.with_suffix(".md").write_text(markdown(rep), encoding="utf-8")
    plot_errors(rep, out.with_suffix(".png"))
    return rep
