"""Issue 9 (session 6, singles): no effect claimed from a fit that has no degrees of freedom
while the noise is only assumed.

Five bending modes of noise only (0.22 %, no std_hz): the loop judges them at the assumed
0.1 %, where the base tuning's residual is "significant"; an added mass (2 parameters) and
p (3) fit the five numbers exactly, so its chi-square says nothing, and no scatter is left
to estimate the noise from (seed-501 case 63 of the blind benchmark claimed 2 kg). The
frequencies come from tests/independent_model.py (a second implementation of M, K), the
noise is what this file adds.
"""
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent))
import independent_model as im  # noqa: E402

from exudyn_rotor.loop.measured import MeasuredData, MeasuredMode  # noqa: E402

#: the first five bending modes of the default rotor (Hz, nearest independent-model modes)
BENDING = (112.4, 455.2, 741.0, 963.8, 1303.9)


def _five_bending_modes(model, rel, seed):
    m = model.copy()
    m.p = np.asarray(model.p, float) * np.array([0.95, 1.04, 0.97])
    M, _, K = im.global_matrices(m)
    f = np.sqrt(np.clip(sla.eigh(K, M, eigvals_only=True), 0.0, None)) / (2 * np.pi)
    sel = [float(min(f, key=lambda x: abs(x - s))) for s in BENDING]
    rng = np.random.default_rng(seed)
    return MeasuredData(source=Path(f"<independent seed {seed}>"), modes=[
        MeasuredMode(label=str(j + 1), frequency_hz=x * (1 + rel * rng.standard_normal()),
                     std_hz=None, speed_rpm=0.0, character=None) for j, x in enumerate(sel)])


def test_untestable_needs_assumed_noise_and_no_dof():
    from exudyn_rotor.loop.diagnosis import untestable
    c0, c1 = SimpleNamespace(tests={"dof": 0}), SimpleNamespace(tests={"dof": 1})
    assert untestable(c0, SimpleNamespace(sigma_assumed=True))
    assert not untestable(c1, SimpleNamespace(sigma_assumed=True))
    assert not untestable(c0, SimpleNamespace(sigma_assumed=False))   # std_hz given


@pytest.mark.slow
def test_five_modes_of_noise_without_std_claim_no_effect(default_model):
    from exudyn_rotor.loop.diagnosis import diagnose
    data = _five_bending_modes(default_model, 2.2e-3, seed=5)
    d = diagnose(default_model, data, effects=["added_mass", "modulus_scale"], progress=False)
    # old code: 'effect found', added mass 2 parameters + p 3 = 5 modes (chi2 13.7 -> 0.28)
    assert d.verdict == "no significant residual", (d.verdict, d.noise.get("verdict_reasons"))
    est = d.noise["estimated"]["rel_std"]
    assert 1.0e-3 < est < 4.0e-3, est          # a scatter near the 0.22 % put in
