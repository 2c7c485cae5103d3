"""The blind grader's broken-bar position identifiability (studies/benchmarks/blind).

References are physical, not typed-in distances: with isotropic bearings the rotor is
axisymmetric, so moving the damaged group round the cage is a rotation of the whole system
and cannot change any frequency (distance 0 up to round-off); a large group fully broken,
seen in shapes at every shaft node, moves the split bending pairs' shapes by far more than
the shape noise.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "studies" / "benchmarks"))

from blind import generator as gen  # noqa: E402 - after the sys.path entry
from blind import grading  # noqa: E402
from blind import identifiability as idf  # noqa: E402


def _truth(model, tmp_path, effect, **over):
    spec = gen.draw_case(model, 3, 0, "broken_bars", 0)
    spec.update({"effects": [effect], "declared_speed_rpm": 0.0, "drop": 0, "f_max": 1500.0,
                 "merge_close": False, "with_std": True, "rel_std": 1e-3, **over})
    return gen.make_case(model, spec, tmp_path / "cases" / "case_0000",
                         tmp_path / "truth" / "case_0000.json")


def _result(side, bar, n, lost, notes=None):
    diag = {"chosen_choice": {"side": side, "bar": bar, "n_bars": n}}
    if notes is not None:
        diag["position_notes"] = notes
    return {"verdict": "effect found", "report": {
        "verdict": "effect found", "chosen_effect": "broken_bars",
        "effect_parameters": {"bars_lost": {"value": lost}}, "diagnostics": diag,
        "effects": [{"name": "broken_bars", "choice": {"side": side, "bar": bar, "n_bars": n},
                     "parameters": {"bars_lost": {"value": lost}}}]}}


NOT_DETERMINED = ["broken-bar position not determined to within 2.5 bars by the frequencies"]


def test_isotropic_bearings_frequencies_only_not_identifiable(default_model, tmp_path):
    m = default_model.copy()
    for b in m.bearings:            # y/z isotropic: the rotor is axisymmetric
        K = np.array(b.K, float)
        K[1, 1] = K[2, 2] = 0.5 * (K[1, 1] + K[2, 2])
        K[4, 4] = K[5, 5] = 0.5 * (K[4, 4] + K[5, 5])
        b.K = K
    eff = {"name": "broken_bars", "side": "left", "bars": [20, 21], "scales": [0.0, 0.0],
           "bars_lost": 2.0}
    truth = _truth(m, tmp_path, eff, with_shapes=False, sensor_set="lateral_dense")
    rec = grading.position_record(m, truth)
    assert rec["check_true"] < 1e-12 and rec["n_other"] > 40
    assert rec["distance"] < 1e-3 < grading.POSITION_CHI2      # rotation: nothing changes
    assert (tmp_path / "grading_cache").is_dir()                # cached in the work dir
    assert grading.position_record(m, truth) == rec
    # right side and size, position 10 bars off: right when the report says the position is
    # not determined, wrong without that statement (and always by the strict rule)
    off = grading.grade(truth, _result("left", 30, 2, 1.8, NOT_DETERMINED), position=rec)
    assert off["right_effects"] and not off["right_effects_strict"]
    assert off["bars_position_identifiable"] is False
    silent = grading.grade(truth, _result("left", 30, 2, 1.8, []), position=rec)
    assert not silent["right_effects"]
    old_run = grading.grade(truth, _result("left", 30, 2, 1.8), position=rec)
    assert not old_run["right_effects"] and old_run["bars_position_stated_undetermined"] is None
    wrong_side = grading.grade(truth, _result("right", 20, 2, 1.8, NOT_DETERMINED), position=rec)
    assert not wrong_side["right_effects"]
    wrong_size = grading.grade(truth, _result("left", 30, 2, 1.2, NOT_DETERMINED), position=rec)
    assert not wrong_size["right_effects"]


def test_big_fault_dense_shapes_identifiable(default_model, tmp_path):
    m = default_model
    eff = {"name": "broken_bars", "side": "right", "bars": [10, 11, 12, 13],
           "scales": [0.0] * 4, "bars_lost": 4.0}
    sensors = [[n, d] for n in range(1, m.n_shaft_nodes + 1) for d in ("v", "w")]
    truth = _truth(m, tmp_path, eff, with_shapes=True, sensors=sensors,
                   sensor_set="lateral_dense", shape_noise=0.01, f_max=3000.0)
    rec = idf.position_distance(m, truth)
    assert rec["distance"] >= grading.POSITION_CHI2
    assert rec["distance"] <= rec["distance_unprojected"]
    # centre 5 bars from every image (0-based 10.5, 51.5, 41.5, 20.5): wrong even when the
    # report calls the position not determined
    off = grading.grade(truth, _result("right", 15, 4, 3.8, NOT_DETERMINED), position=rec)
    assert off["bars_position_error"] == 5.0
    assert off["bars_position_identifiable"] is True and not off["right_effects"]
    # the right group is right by both rules
    ok = grading.grade(truth, _result("right", 10, 4, 3.8, []), position=rec)
    assert ok["right_effects"] and ok["right_effects_strict"]


def test_no_record_keeps_the_strict_rule(default_model, tmp_path):
    truth = {"class": "broken_bars", "effects": [{"name": "broken_bars", "side": "left",
                                                  "bars": [5], "scales": [0.0], "bars_lost": 1.0}]}
    assert grading.needs_position(truth)
    assert grading.position_record(None, truth) is None
    assert not grading.needs_position({"class": "single", "effects": []})


if __name__ == "__main__":
    pytest.main([__file__, "-q"])
