"""A diagnosis on the refined mesh speaks the user's node numbering (issue 9.6).

When the model's discretization error exceeds the noise the diagnosis runs on a model with
every shaft element split (loop/mesh.py): its node 2k - 1 is the user's node k, its node 2k
lies between the user's nodes k and k + 1. Every node that leaves the package (the
localisation's nodes, labels and sentence, an effect's choice and description, messages)
must be in the user's numbering. References: the user's model itself (its node positions
and bearing nodes) and, end to end, what this file puts into the independent model
(tests/independent_model.py) on the refined mesh.
"""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent))
import independent_model as im  # noqa: E402

from exudyn_rotor.loop.diagnosis import diagnose, location_matrices  # noqa: E402
from exudyn_rotor.loop.measured import MeasuredData, MeasuredMode, sensor_indices  # noqa: E402
from exudyn_rotor.loop.mesh import Numbering, refine_model  # noqa: E402
from exudyn_rotor.loop.report import build_report, markdown  # noqa: E402

SENSOR_NODES = (1, 4, 6, 9, 12, 15, 16)


def test_refined_nodes_named_in_the_users_numbering(default_model):
    fine, nmap = refine_model(default_model)
    nn = Numbering.of_refined(fine, nmap)
    x = np.asarray(default_model.shaft.node_x)
    n_user = default_model.n_nodes
    for k in range(1, default_model.n_nodes + 1):
        assert nn.user_node(nmap[k]) == k
    # refined node 14 lies between the user's nodes 7 and 8, at their mid-point
    assert nn.user_node(14) is None and nn.nodes([14]) == [7, 8]
    assert f"{0.5 * (x[6] + x[7]):.3f} m" in nn.node_text(14) and "nodes 7 and 8" in nn.node_text(14)
    assert nn.choice({"node": 14}) == {"between_nodes": [7, 8], "x_m": pytest.approx(0.5 * (x[6] + x[7]))}
    assert nn.choice({"node": 13}) == {"node": 7}
    assert nn.text("added_mass (node 13); added_mass (node 14)").startswith("added_mass (node 7); added_mass (between nodes 7 and 8")
    # every location of the refined model, labelled and numbered as the user's model
    bearing_nodes = {b.node for b in default_model.bearings}
    seen_bearings = set()
    for label, part, nodes, *_ in location_matrices(fine, nn):
        assert set(nodes) <= set(range(1, n_user + 1)), (label, nodes)
        if part == "bearings":
            seen_bearings |= set(nodes)
            assert any(f"node {b}" in label for b in bearing_nodes), label
    assert seen_bearings == bearing_nodes
    shaft = [(lab, nodes) for lab, part, nodes, *_ in location_matrices(fine, nn) if part == "shaft"]
    assert len(shaft) == 3 * fine.shaft.n_elements
    # refined element 10 (refined nodes 10-11) is the second half of the user's element 5
    lab = next(lab for lab, nodes in shaft if "element 5 " in lab and "second half" in lab)
    assert f"x = {0.5 * (x[4] + x[5]):.3f}-{x[5]:.3f} m" in lab
    assert all(nodes == [5, 6] for lab, nodes in shaft if "element 5 " in lab)


def _fine_data(model, modify, seed=8, noise=3e-4):
    """Modes of the independent model on the refined mesh (p 3 % off), ``modify(fine, M, K)``
    returning the changed (M, K); sensors in the user's numbering."""
    m2 = model.copy()
    m2.p = np.asarray(model.p, float) * 1.03
    fine, nmap = refine_model(m2)
    M, K = modify(fine, *im.global_matrices(fine)[::2])
    w2, X = sla.eigh(K, M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    rng = np.random.default_rng(seed)
    sens = [(nd, d) for nd in list(SENSOR_NODES) + [r.node for r in model.rings] for d in ("v", "w", "phi")]
    idx = sensor_indices([(nmap[n], d) for n, d in sens])
    keep = [k for k in range(len(f)) if 1.0 < f[k] <= 4000.0]
    modes = [MeasuredMode(label=str(j + 1), frequency_hz=float(f[k] * (1 + noise * rng.standard_normal())),
                          std_hz=float(noise * f[k]), speed_rpm=0.0, character=None)
             for j, k in enumerate(keep)]
    shapes = np.column_stack([X[idx, k] + 0.02 * np.abs(X[idx, k]).max() * rng.standard_normal(len(idx))
                              for k in keep]).astype(complex)
    return MeasuredData(source=Path("<fine mesh>"), modes=modes, sensors=sens, shapes=shapes)


@pytest.mark.slow
def test_refined_localisation_in_the_users_numbering(default_model):
    # a 6 % softer lateral stiffness of refined element 9 (refined nodes 9-10): the first
    # half of the user's element 5 (nodes 5-6); small enough that the mesh error dominates
    def soften(fine, M, K):
        return M, im.soften_lateral(fine, K, 8, 0.06)

    data = _fine_data(default_model, soften)
    d = diagnose(default_model, data, effects=["bearing_stiffness", "added_mass"], progress=False)
    assert d.mesh["diagnosed_on"] == "refined model", d.mesh
    rep = build_report(d)
    assert d.verdict == "unexplained residual"
    loc = rep["localisation"]
    assert loc["part"] == "shaft" and set(loc["nodes"]) == {5, 6}, loc
    assert "shaft element 5 (nodes 5-6), its first half" in loc["sentence"], loc["sentence"]
    diag = rep["diagnostics"]["localisation"]
    assert all(int(k) <= default_model.n_nodes for k in diag["node_scores"])
    for r in diag["top_locations"] + diag["supports"] + diag["rings"]:
        assert set(r["nodes"]) <= set(range(1, default_model.n_nodes + 1)), r
    assert loc["sentence"] in markdown(rep)


@pytest.mark.slow
def test_refined_added_mass_in_the_users_numbering(default_model):
    # 1 kg at refined node 23 = the user's node 12
    from exudyn_rotor.model.schema import Disk

    def add_mass(fine, M, K):
        fine.disks.append(Disk(node=23, mass=1.0, polar_inertia=0.0, diametral_inertia=0.0, name="x"))
        return im.global_matrices(fine)[0], K

    data = _fine_data(default_model, add_mass)
    d = diagnose(default_model, data, effects=["added_mass"], progress=False)
    assert d.mesh["diagnosed_on"] == "refined model", d.mesh
    rep = build_report(d)
    assert rep["chosen_effect"] == "added_mass"
    ch = rep["effects"][0]["choice"]
    user = {ch["node"]} if "node" in ch else set(ch["between_nodes"])
    assert user <= {11, 12, 13}, ch                 # within a user element of node 12
    assert rep["diagnostics"]["chosen_choice"] == ch
    desc = rep["effects"][0]["description"]
    assert desc == (f"node {ch['node']}" if "node" in ch else
                    f"between nodes {ch['between_nodes'][0]} and {ch['between_nodes'][1]} (x = {ch['x_m']:.3f} m)")
    for c in rep["candidates"]:
        assert c["choice"].get("node", 0) <= default_model.n_shaft_nodes, c["choice"]
    for m in rep["diagnostics"]["messages"]:
        for k in range(default_model.n_shaft_nodes + 1, 2 * default_model.n_shaft_nodes):
            assert f"node {k})" not in m and f"node {k};" not in m, m
