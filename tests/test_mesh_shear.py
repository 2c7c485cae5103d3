"""Issue 9 item 6: a coarse Rayleigh model against finer Timoshenko "measured" physics.

The measured data come from the blind benchmark's own generator (tests/independent_model.py
matrices on a three times finer shaft mesh with the Timoshenko element, kappa = Cowper's,
i.e. kappa_factor 1): the physics the coarse model lacks is shear deformation, and the
expected values are the generator's truth, not values produced by the loop.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "studies" / "benchmarks"))
from blind import generator as gen  # noqa: E402 - the blind benchmark's independent generator
from blind import grading  # noqa: E402

from exudyn_rotor.loop.basefit import effect_search, guarded_base_fit  # noqa: E402
from exudyn_rotor.loop.effects import get_effect  # noqa: E402
from exudyn_rotor.loop.measured import load_measured  # noqa: E402
from exudyn_rotor.loop.sensitivity import CachedAssembler  # noqa: E402


def _case(default_model, tmp_path, seed=101, index=11):
    spec = gen.draw_case(default_model, seed, index, "coarse_fine", 0)
    assert spec["effects"][0]["name"] == "mesh_refinement" and spec["effects"][0]["shear"]
    return gen.make_case(default_model, spec, tmp_path / "c", tmp_path / "t.json")


@pytest.mark.slow
def test_shear_searched_with_the_effect_on_pairs_what_the_base_fit_cannot(default_model, tmp_path):
    """Seed-101 case 11 (frequencies only, v sensors, no std_hz): the base search absorbs the
    shear into p (p2 = 1.26 where the truth is 0.96) and leaves chi2 ~1200 on 10 modes; the
    same global search with shear on pairs every mode at once, near the noise."""
    truth = _case(default_model, tmp_path)
    data = load_measured(truth["folder"], n_nodes=default_model.n_nodes)
    asm = CachedAssembler()
    bf = guarded_base_fit(default_model, data, 0.0, asm)
    eff = get_effect("shear_deformation")
    fit, tg = effect_search(default_model, data, bf.target, [(eff, {"start_kappa": 1.0})], asm)
    assert tg.labels == bf.target.labels
    assert bf.fit.chi2 > 20 * tg.n                      # p alone cannot explain the data
    # the truth's noise: chi2 at the generator's sigma near its degrees of freedom
    sig = {m["label"]: m["sigma_hz"] for m in truth["modes"]}
    z = (fit.f_model - tg.f_meas) / np.array([sig[lab] for lab in tg.labels])
    assert float(z @ z) < 3.0 * (tg.n - fit.k), z
    assert dict(zip(fit.names, fit.values))["kappa_factor"] == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
def test_blind_seed101_fine_timoshenko_is_shear_deformation(default_model, tmp_path):
    """The whole close-loop pipeline on that case, graded by the benchmark's own grading:
    main before this branch ended 'unexplained residual' (bearing_orthotropy + spin_speed
    tried, chi2 p 6e-30)."""
    import bench_loop_blind as bench

    from exudyn_rotor import default_model_path
    truth = _case(default_model, tmp_path)
    res = bench.run_case(truth["folder"], str(default_model_path()))
    row = grading.grade(truth, res)
    assert row["right_verdict"] and row["right_effects"], (res["verdict"], res.get("report"))
    assert res["report"]["effect_parameters"]["kappa_factor"]["value"] == pytest.approx(1.0, abs=0.05)
    assert row["after_over_noise"] < 1.5
