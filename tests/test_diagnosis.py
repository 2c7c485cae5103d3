"""The diagnosis on seeded synthetic data whose effect the pipeline is not told.

Truth (effect, location, magnitude, p) comes from :mod:`exudyn_rotor.loop.synthetic`,
which computes the "measured" modes with the core damped modal solver and adds 0.1 %
frequency / 3 % shape noise. Default tests are a fast path: few seeds and, where the
verdict does not depend on it, a reduced candidate list (named in each test); the full
sweep over all effects and 100+ seeds is marked slow (and is studies/close_the_loop.py).
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from exudyn_rotor.loop.diagnosis import diagnose
from exudyn_rotor.loop.report import build_report
from exudyn_rotor.loop.synthetic import ABOVE_NOISE_CHI2, make_case, signal_chi2

REPORT_KEYS = {"verdict", "chosen_effect", "effect_parameters", "error_before", "error_after",
               "holdout", "candidates", "pairs", "effects", "localisation"}


def _check_found(d, case, name):
    assert d.verdict == "effect found", d.noise["verdict_reasons"]
    assert d.chosen.name == name
    rep = build_report(d)
    assert rep["error_after"]["rms_rel"] * 5 <= rep["error_before"]["rms_rel"]
    truth = case.truth["values"]
    for k, v in rep["effect_parameters"].items():
        same_place = all(d.chosen.choice.get(q) == w for q, w in case.truth["choice"].items()
                         if q in ("node", "side"))
        if v["identified"] and k in truth and same_place:
            assert abs(v["value"] - truth[k]) <= 3 * v["std"], (k, v, truth[k])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_only_gives_no_significant_residual(default_model, seed):
    # the verdict 'no significant residual' is decided by the base fit's noise test,
    # before any candidate: one candidate suffices here (fast path)
    case = make_case(100 + seed, "none", default_model)
    d = diagnose(default_model, case.data, effects=["modulus_scale"], progress=False)
    assert d.verdict == "no significant residual"
    assert d.chosen is None


@pytest.mark.parametrize("name,seed", [pytest.param("bearing_stiffness", 10, marks=pytest.mark.slow),
                                       ("added_mass", 2), ("magnetic_pull", 3),
                                       pytest.param("modulus_scale", 0, marks=pytest.mark.slow)])
def test_library_effect_is_found_among_confusers(default_model, name, seed):
    case = make_case(seed, name, default_model)
    assert signal_chi2(case, default_model) > ABOVE_NOISE_CHI2
    confusers = ["bearing_stiffness", "added_mass", "modulus_scale", "magnetic_pull"]
    effs = [name] + [c for c in confusers if c != name][:2]
    d = diagnose(default_model, case.data, effects=effs, progress=False)
    _check_found(d, case, name)


def test_out_of_library_is_not_claimed_and_is_localised(default_model):
    # the first seed (from 1) whose local bending-stiffness loss is above the noise
    for seed in range(1, 20):
        case = make_case(seed, "element_stiffness", default_model)
        if signal_chi2(case, default_model) > ABOVE_NOISE_CHI2:
            break
    el = case.truth["choice"]["element"]
    d = diagnose(default_model, case.data,
                 effects=["added_mass", "packet_bending_stiffness", "bearing_stiffness",
                          "modulus_scale"], progress=False)
    assert d.verdict == "unexplained residual"
    loc = d.localisation
    assert loc["families"] and max(loc["families"], key=loc["families"].get) == "lateral"
    top_nodes = [int(k) for k in list(loc["node_scores"])[:3]]
    assert el in top_nodes or el + 1 in top_nodes, (el, loc["node_scores"])


def test_cli_close_loop_writes_report(tmp_path, default_model):
    from exudyn_rotor import default_model_path
    case = make_case(7, "bearing_stiffness", default_model, folder=tmp_path / "data")
    out = tmp_path / "rep" / "out.json"
    r = subprocess.run([sys.executable, "-m", "exudyn_rotor.cli", "close-loop",
                        str(default_model_path()), str(tmp_path / "data"), "--report", str(out),
                        "--effects", "bearing_stiffness,modulus_scale", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert set(rep) == REPORT_KEYS                   # exactly the keys of issue 5
    assert "localisation" in json.loads(out.with_suffix(".diagnostics.json").read_text())
    assert rep["verdict"] in ("effect found", "no significant residual", "unexplained residual")
    assert {"rms_rel", "max_rel", "per_mode"} <= set(rep["error_before"])
    assert {"rms_rel", "max_rel", "per_mode"} <= set(rep["error_after"])
    for c in rep["candidates"]:
        assert {"name", "explained_fraction", "bic", "parameters"} <= set(c)
    for p in rep["pairs"]:
        assert {"model_mode", "measured_mode", "mac"} <= set(p)
    assert out.with_suffix(".md").is_file() and out.with_suffix(".png").is_file()
    assert rep["chosen_effect"] == case.truth["effect"]


@pytest.mark.parametrize("args", [["--effects", "no_such_effect"], []])
def test_cli_bad_input_exit_code_2(tmp_path, args):
    from exudyn_rotor import default_model_path
    r = subprocess.run([sys.executable, "-m", "exudyn_rotor.cli", "close-loop",
                        str(default_model_path()), str(tmp_path / "missing"),
                        "--report", str(tmp_path / "o.json")] + args,
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stderr.strip()


# ---------------------------------------------------------------------------------
# the full sweep (slow): the Proof section of issue 5
# ---------------------------------------------------------------------------------
LIB = ["shear_deformation", "bearing_stiffness", "bearing_orthotropy", "magnetic_pull",
       "broken_bars", "added_mass", "packet_bending_stiffness", "spin_speed", "modulus_scale"]


@pytest.mark.slow
def test_sweep_library_effects(default_model):
    found = total = 0
    ratios, cover = [], []
    for k in range(108):
        name = LIB[k % len(LIB)]
        case = make_case(1000 + k, name, default_model)
        if signal_chi2(case, default_model) < ABOVE_NOISE_CHI2:
            continue
        d = diagnose(default_model, case.data, progress=False)
        total += 1
        if d.verdict == "effect found" and d.chosen.name == name:
            found += 1
            rep = build_report(d)
            ratios.append(rep["error_before"]["rms_rel"] / rep["error_after"]["rms_rel"])
            if all(d.chosen.choice.get(q) == v for q, v in case.truth["choice"].items()
                   if q in ("node", "side")):
                for pk, v in rep["effect_parameters"].items():
                    if v["identified"] and pk in case.truth["values"]:
                        cover.append(abs(v["value"] - case.truth["values"][pk]) <= 3 * v["std"])
    assert total > 50
    assert found / total >= 0.9
    assert np.median(ratios) >= 5
    assert np.mean(cover) >= 0.9


@pytest.mark.slow
def test_sweep_noise_only(default_model):
    v = [diagnose(default_model, make_case(2000 + s, "none", default_model).data,
                  effects=["modulus_scale"], progress=False).verdict for s in range(100)]
    assert np.mean([x == "no significant residual" for x in v]) >= 0.95


@pytest.mark.slow
def test_sweep_out_of_library(default_model):
    bad = 0
    for s in range(20):
        case = make_case(3000 + s, ["element_stiffness", "flexible_ring"][s % 2], default_model)
        d = diagnose(default_model, case.data, progress=False)
        bad += d.verdict == "effect found"
    assert bad <= 2
