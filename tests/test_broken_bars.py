"""Cage faults at their true position and size (issue 9, item 2): loop/cage.py's position scan
and the detectability statement of loop/diagnosis.py.

References: the mirror and half-turn symmetry of the cage with y/z-orthotropic bearings
(the frequencies of a bar group at angle beta equal those at -beta and beta + pi), and the
blind benchmark's independent generator (studies/benchmarks/blind: its own matrices, noise
model, shapes and p-projected signal-to-noise ratio), whose truth is never seen by the loop.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from exudyn_rotor.loop import cage
from exudyn_rotor.loop.basefit import guarded_base_fit
from exudyn_rotor.loop import diagnosis
from exudyn_rotor.loop.measured import load_measured
from exudyn_rotor.loop.sensitivity import CachedAssembler

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "studies" / "benchmarks"))

from blind import generator as gen  # noqa: E402 - after the sys.path entry


def test_fold_and_images_are_the_symmetry_group():
    for c in (0.0, 3.0, 7.5, 20.0, 44.5, 61.0):
        imgs = cage.image_centres(c, 62)
        assert np.allclose(cage.fold(imgs, 62), cage.fold(c, 62))
        assert 0.0 <= cage.fold(c, 62) <= 62 / 4
    assert list(cage.image_centres(5.0, 62)) == [5.0, 26.0, 36.0, 57.0]
    # with an angle offset of half a bar pitch the image -beta of bar 0 is bar -1
    off = np.pi / 62
    assert -1.0 % 62 in cage.image_centres(0.0, 62, off)
    assert np.isclose(cage.fold(0.0, 62, off), cage.fold(61.0, 62, off))


def _sensors(model, kind):
    ns = model.n_shaft_nodes
    if kind == "lateral_few":
        return [[n, d] for n in (1, 5, 9, 12, ns) for d in ("v", "w")]
    rings = [r.node for r in model.rings] if kind == "full" else []
    return [[n, d] for n in list(range(1, ns + 1)) + rings for d in ("v", "w")]


def _case(model, tmp_path, bars, scales, side="left", sensor_set="full", **over):
    spec = gen.draw_case(model, 5, 0, "broken_bars", 0)
    spec.update({"sensor_set": sensor_set, "sensors": _sensors(model, sensor_set),"effects": [{"name": "broken_bars", "side": side, "bars": bars, "scales": scales,
                              "bars_lost": float(sum(1 - s for s in scales))}],
                 "declared_speed_rpm": 0.0, "drop": 0, "merge_close": False, "f_max": 2500.0,
                 "with_std": True, "with_character": False, **over})
    truth = gen.make_case(model, spec, tmp_path / "case", tmp_path / "truth.json")
    data = load_measured(tmp_path / "case", n_nodes=model.n_nodes)
    return spec, truth, data


def _scan(model, spec, data, sizes):
    e = spec["effects"][0]
    m = model.copy()
    m.p = np.array(spec["p_true"])
    asm = CachedAssembler()
    speed, _ = diagnosis.test_speed(data)
    bf = guarded_base_fit(m, data, speed, asm)
    return cage.scan_positions(m, bf.target, e["side"], sizes, e["bars_lost"], spec["p_true"],
                               bf.fit.indices, speed, asm)


def test_frequencies_are_equal_at_the_images(default_model):
    """The symmetry the scan relies on (it scans half a turn and folds the mirror images):
    the model's frequencies with a group at bars 9-10 equal those at 40-41 (beta + pi) and at
    54-55 and 23-24 (-beta, pi - beta), and differ at bars 14-15."""
    from exudyn_rotor.assembly.system import assemble
    from exudyn_rotor.analysis.modal import solve_modes
    from exudyn_rotor.loop.effects import get_effect

    eff = get_effect("broken_bars")

    def freqs(bar):
        m = eff.apply(default_model, {"bars_lost": 1.5}, {"side": "left", "bar": bar, "n_bars": 2})
        return np.array([x.frequency_hz for x in solve_modes(assemble(m), 0.0).modes])[6:40]
    f0 = freqs(9)
    for bar in (40, 54, 23):          # 0-based centres 8.5 -> 39.5, -8.5 = 53.5, 31 - 8.5 = 22.5
        assert np.max(np.abs(freqs(bar) / f0 - 1)) < 1e-9, bar
    assert np.max(np.abs(freqs(14) / f0 - 1)) > 1e-7


def test_position_from_shapes_within_one_bar(default_model, tmp_path):
    """Measured shapes at the ring and shaft sensors fix the group's angle (the split pairs'
    orientation); frequencies alone do not (the report says so)."""
    bars, scales = [40, 41, 42], [0.1, 0.3, 0.2]
    spec, _, data = _case(default_model, tmp_path, bars, scales, with_shapes=True,
                          sensor_set="full", rel_std=5e-4, shape_noise=0.02)
    sc = _scan(default_model, spec, data, [3, 4])
    true_c = (bars[0] - 1) + (len(bars) - 1) / 2.0
    err = min(abs(((sc.centre[sc.chosen] - x) + 31) % 62 - 31) for x in cage.image_centres(true_c, 62))
    assert err <= 1.0, (sc.centre[sc.chosen], true_c)
    assert sc.determined and sc.shape_sigma is not None
    assert "group centre at bar" in sc.sentence()


def test_position_not_claimed_from_frequencies_alone(default_model, tmp_path):
    spec, _, data = _case(default_model, tmp_path, [40, 41, 42], [0.1, 0.3, 0.2],
                          with_shapes=False, sensor_set="lateral_few", rel_std=1e-3)
    sc = _scan(default_model, spec, data, 3)
    assert not sc.determined
    assert "not determined" in sc.sentence()


def test_detectability_matches_the_generators_signal_to_noise(default_model, tmp_path):
    """The linearised z-norm per bar lost (p directions projected out) times the true loss
    agrees with the generator's own nonlinear p-projected signal-to-noise ratio."""
    bars, scales = [20, 21], [0.3, 0.5]
    spec, truth, data = _case(default_model, tmp_path, bars, scales, with_shapes=True,
                              sensor_set="lateral_dense", rel_std=5e-4)
    asm = CachedAssembler()
    speed, _ = diagnosis.test_speed(data)
    bf = guarded_base_fit(default_model, data, speed, asm)
    det = diagnosis.detectable_broken_bars(default_model, bf.target, bf.fit, asm)
    zpb = det["broken_bars_criteria"]["left"]["z_norm_per_bar"]
    b = spec["effects"][0]["bars_lost"]
    assert zpb * b == pytest.approx(truth["snr_each"][0], rel=0.3)
    b_min = det["broken_bars_min_bars_lost"]["left"]
    assert b_min * zpb >= np.sqrt(10.0)      # at least the BIC test's chi-square of 10


@pytest.mark.slow
def test_diagnosis_finds_side_position_and_size_with_shapes(default_model, tmp_path):
    """End to end on the independent generator's data (nominal p offset by the generator):
    side, centre within one bar of an image, bars lost within 0.5 bar (grading.py's "right").
    The frequencies leave the torsion couplings p1, p2 unidentified (collinear); at the values
    the fit wanders to, p2 turns the split pairs' shapes and the scan put the centre 3-4 bars
    off: the position is scanned with them held at the model's values, and the note says
    where the fitted values would have put it."""
    from blind import grading

    from exudyn_rotor.loop.report import build_report
    bars, scales = [12, 13], [0.0, 0.4]
    spec, truth, data = _case(default_model, tmp_path, bars, scales, side="right", with_shapes=True,
                              sensor_set="full", rel_std=5e-4, shape_noise=0.02)
    d = diagnosis.diagnose(default_model, data, progress=False)
    rep = build_report(d)
    claim = [c for c in grading.claimed_effects(rep) if c["name"] == "broken_bars"]
    assert d.verdict == "effect found" and claim
    err = grading.bar_errors(spec["effects"][0], claim[0], 62)
    assert err["side_ok"] and err["position_error"] <= 1.0 and abs(err["bars_lost_error"]) <= 0.5
    notes = " ".join(n for c in d.candidates if c.name == "broken_bars" for n in c.notes)
    assert "held at the model's value" in notes


def test_held_tuning_note_says_where_the_fitted_values_would_put_the_group():
    """broken_bars.held_sentence: the same folded position (within POSITION_TOL) is said to be
    the same; a position more than POSITION_TOL away (in the folded domain) is named."""
    from types import SimpleNamespace

    from exudyn_rotor.loop.effects.broken_bars import held_sentence

    def scan(c):
        return SimpleNamespace(count=62, offset=0.0, centre=np.array([c]), chosen=0)
    vals = {"p1": 0.70, "p2": 1.97}
    same = held_sentence(scan(12.0), scan(42.5), ["p1", "p2"], vals)   # 42.5 folds to 11.5
    assert "give the same position" in same and "would" not in same
    far = held_sentence(scan(15.5), scan(12.5), ["p2"], vals)
    assert "would put the group centre at bar 16.5" in far and "p2 = 1.97" in far
    assert "p1" not in far


@pytest.mark.slow
def test_position_from_shapes_on_random_faults(default_model, tmp_path):
    """Eight random faults (side, 1-4 bars, scales 0..0.5, ring+shaft or dense lateral sensors,
    2 % shape noise) from the independent generator: at the true p and bars lost the scan puts
    every group centre within one bar of an image of the true centre."""
    rng = np.random.default_rng(5)
    errs = []
    for k in range(8):
        n, b0 = int(rng.integers(1, 5)), int(rng.integers(1, 63))
        side = str(rng.choice(["left", "right"]))
        bars = [((b0 - 1 + j) % 62) + 1 for j in range(n)]
        scales = list(rng.uniform(0.0, 0.5, n))
        sset = str(rng.choice(["full", "lateral_dense"]))
        (tmp_path / str(k)).mkdir()
        spec, _, data = _case(default_model, tmp_path / str(k), bars, scales, side=side,
                              with_shapes=True, sensor_set=sset, rel_std=5e-4, shape_noise=0.02)
        e = spec["effects"][0]
        sc = _scan(default_model, spec, data, cage.group_sizes(e["bars_lost"], n))
        true_c = (bars[0] - 1) + (n - 1) / 2.0
        errs.append(min(abs(((sc.centre[sc.chosen] - x) + 31) % 62 - 31)
                        for x in cage.image_centres(true_c, 62)))
    assert max(errs) <= 1.0, errs


def test_a_loss_at_its_bound_is_scanned_in_larger_groups(default_model, tmp_path):
    """A fit whose bars lost sits at its bound (2 of a 2-bar group: every bar fully broken)
    asks for a larger group: the scan tries 3 and 4 bars and, on the generator's 4-bar fault
    (2.1 bars lost, dense lateral shapes), puts the centre within one bar of an image."""
    from types import SimpleNamespace

    from exudyn_rotor.loop.effects import get_effect
    bars = [36, 37, 38, 39]
    spec, _, data = _case(default_model, tmp_path, bars, [0.5, 0.45, 0.45, 0.5], side="right",
                          with_shapes=True, sensor_set="lateral_dense", rel_std=5e-4, shape_noise=0.02)
    asm = CachedAssembler()
    speed, _ = diagnosis.test_speed(data)
    bf = guarded_base_fit(default_model, data, speed, asm)
    eff = get_effect("broken_bars")

    def scan(lost):
        fit = SimpleNamespace(names=["p1", "p2", "p3", "bars_lost"], values=[*spec["p_true"], lost],
                              choice={"side": "right", "bar": 6, "n_bars": 2}, indices=bf.fit.indices,
                              state=SimpleNamespace(speed_rpm=speed))
        return eff._scan(default_model, bf.target, fit, asm, None)
    assert set(scan(1.5).n_bars) == {2, 3}
    sc = scan(2.0)
    assert set(sc.n_bars) == {3, 4}
    true_c = (bars[0] - 1) + 1.5
    err = min(abs(((sc.centre[sc.chosen] - x) + 31) % 62 - 31) for x in cage.image_centres(true_c, 62))
    assert err <= 1.0, (sc.centre[sc.chosen], true_c)
