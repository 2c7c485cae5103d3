"""Issue 9 item 4: an unexplained residual located at the right part.

A frequency-dependent support or ring (two columns and a resonance chosen from a grid) always
explains a little more of a residual than one static location; it is reported only when it
explains a real share of what the static location leaves (``locate.DYN_GAIN_MIN``).
"""
import sys
from pathlib import Path

import pytest

from exudyn_rotor.loop.locate import DYN_GAIN_MIN, summarise

ROOT = Path(__file__).resolve().parents[1]


def _static(score):
    return {"location": "shaft element 5 (nodes 5-6) lateral stiffness", "part": "shaft",
            "nodes": [5, 6], "family": "lateral", "kind": "stiffness", "score": score,
            "change": -0.4}


def _ring(reduction):
    return {"nodes": [17, 18], "kind": "mass", "frequency_dependent": True,
            "chi2_reduction_dynamic": reduction, "chi2_reduction_static": 0.5 * reduction,
            "resonance_hz": 900.0, "per_mode": [{"f_hz": 500.0, "mass_change": 0.2}]}


def test_a_dynamic_ring_that_adds_little_to_a_static_location_is_not_reported():
    rr = 1000.0
    # static explains 620 of 1000; the ring 680: 60 of the 380 left (16 %) < DYN_GAIN_MIN
    out = summarise([_static(0.62)], [], rr, 22, rings=[_ring(680.0)])
    assert out["part"] == "shaft" and out["nodes"] == [5, 6] and not out["frequency_dependent"]
    # a ring that explains most of what the static location leaves is reported
    gain = 0.62 * rr + (DYN_GAIN_MIN + 0.5) * 0.38 * rr
    out = summarise([_static(0.62)], [], rr, 22, rings=[_ring(gain)])
    assert out["part"] == "rings" and out["frequency_dependent"]


@pytest.mark.slow
def test_blind_local_stiffness_loss_is_located_in_the_shaft(default_model, tmp_path):
    """Seed-211 case 3 of the blind benchmark (element 4 at 40 % of its stiffness,
    frequencies only): main located it at the end rings (a ring mass changing from mode to
    mode explained 68 % of the residual, the static shaft element beside the true one 62 %).
    This case was looked at when DYN_GAIN_MIN was chosen (with seeds 47 and 101)."""
    sys.path.insert(0, str(ROOT / "studies" / "benchmarks"))
    import bench_loop_blind as bench
    from blind import generator as gen
    from blind import grading

    from exudyn_rotor import default_model_path
    spec = gen.draw_case(default_model, 211, 3, "out_of_library", 1)
    assert spec["effects"][0]["name"] == "local_stiffness_loss"
    truth = gen.make_case(default_model, spec, tmp_path / "c", tmp_path / "t.json")
    res = bench.run_case(truth["folder"], str(default_model_path()))
    row = grading.grade(truth, res)
    assert row["right_verdict"] and row["located"], res["report"]["localisation"]
    el = spec["effects"][0]["element"]
    assert set(res["report"]["localisation"]["nodes"]) & {el, el + 1, el + 2}
