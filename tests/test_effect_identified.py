"""Issue 9 (session 6, singles): an effect whose parameters trade only against each other is
identified as an effect (selection.effect_identified).

An added mass near a shaft end acts on the lateral modes through its mass and its diametral
inertia alike: the data fix their combination (chi2 3442 -> 8 in seed-501 case 120), the two
parameters are correlated by 0.98 and neither alone was 'identified', so the accept test
rejected the effect. The flags below are those updating.identifiability writes; the cases
are constructed (analytic), not fitted.
"""
from types import SimpleNamespace

import numpy as np

from exudyn_rotor.loop.selection import effect_identified

NAMES = ["p1", "p2", "p3", "mass", "gyration_radius"]


def _fit(flags, corr_pairs):
    c = np.eye(len(NAMES))
    for a, b, r in corr_pairs:
        i, j = NAMES.index(a), NAMES.index(b)
        c[i, j] = c[j, i] = r
    return SimpleNamespace(names=NAMES, identified=[f == "identified" for f in flags],
                           flags=flags, correlation=c)


EFF = ["mass", "gyration_radius"]
COL = "collinear with {} (|corr| > 0.95)"


def test_collinear_only_with_each_other_is_identified():
    f = _fit(["identified"] * 3 + [COL.format("gyration_radius"), COL.format("mass")],
             [("mass", "gyration_radius", -0.98)])
    assert effect_identified(f, EFF)


def test_collinear_with_p_is_not_identified():
    # the effect trades against the base tuning p: p could explain the same residual
    f = _fit(["identified", "identified", COL.format("mass"), COL.format("p3, gyration_radius"),
              COL.format("mass")], [("mass", "gyration_radius", 0.98), ("mass", "p3", 0.97)])
    assert not effect_identified(f, EFF)


def test_unconstrained_or_bound_is_not_identified():
    for bad in ("data barely constrain it (posterior std > half the prior std); "
                + COL.format("gyration_radius"), "at its bound; " + COL.format("gyration_radius")):
        f = _fit(["identified"] * 3 + [bad, COL.format("mass")],
                 [("mass", "gyration_radius", 0.98)])
        assert not effect_identified(f, EFF)


def test_one_identified_parameter_suffices_and_one_parameter_alone_needs_its_own():
    f = _fit(["identified"] * 4 + ["data barely constrain it (posterior std > half the prior std)"], [])
    assert effect_identified(f, EFF)
    g = _fit(["identified"] * 3 + [COL.format("p3"), "identified"], [("mass", "p3", 0.99)])
    assert not effect_identified(g, ["mass"])
