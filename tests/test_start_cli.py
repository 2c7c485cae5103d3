"""`exudyn-rotor start` and `exudyn-rotor fatigue` end to end (short runs)."""
import json

import numpy as np
import pytest

from exudyn_rotor.cli import main

BUNDLED = "models/squirrel_cage_rotor.toml"


@pytest.fixture(scope="module")
def start_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("start") / "dol"
    assert main(["start", BUNDLED, "--supply", "dol", "--duration", "0.08", "--switch-angle", "45",
                 "--out", str(out)]) == 0
    return out


def test_start_writes_everything(start_dir):
    names = {p.name for p in start_dir.iterdir()}
    for f in ("start.npz", "fatigue.json", "damage.csv", "summary.json", "manifest.json", "torque_speed.png",
              "torque_vs_speed.png", "coupling_torque.png", "bar_stress.png", "damage_polar.png", "spectrogram.png"):
        assert f in names
    d = np.load(start_dir / "start.npz")
    n = len(d["time"])
    assert d["q"].shape == (n, 108) and d["stator_currents_abc"].shape == (n, 3)
    assert d["bar_damage"].shape == (124, 2)
    # balanced three-phase currents sum to zero
    assert np.max(np.abs(d["stator_currents_abc"].sum(axis=1))) < 1e-9 * np.max(np.abs(d["stator_currents_abc"]))
    s = json.loads((start_dir / "summary.json").read_text())
    assert s["peak_airgap_torque_Nm"] > 1.5 * s["rated_torque_Nm"]     # DOL transient


def test_fatigue_reevaluates_with_other_sn(start_dir, tmp_path, capsys):
    base = np.load(start_dir / "start.npz")["bar_damage"]
    out = tmp_path / "fat"
    # joint amplitude halved with slope 3: damage x 2^3 exactly (same cycles)
    assert main(["fatigue", str(start_dir / "start.npz"), "--sn-joint", "12.5e6:2e6:3:200e6",
                 "--out", str(out)]) == 0
    rows = np.genfromtxt(out / "damage.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert np.allclose(rows["damage_ring_joint"], 8.0 * base[:, 1], rtol=1e-5)
    assert np.allclose(rows["damage_packet_face"], base[:, 0], rtol=1e-5)


@pytest.mark.parametrize("argv", [
    ["start", BUNDLED, "--supply", "dol", "--duration", "-1", "--out", "X"],
    ["start", BUNDLED, "--supply", "star", "--duration", "1", "--out", "X"],
    ["start", BUNDLED, "--supply", "dol", "--duration", "0.01", "--interrupt", "0.5", "--out", "X"],
    ["fatigue", "no_such_file.npz"],
])
def test_bad_input_exits_2(argv, tmp_path, capsys):
    argv = [str(tmp_path / a) if a == "X" else a for a in argv]
    with pytest.raises(SystemExit) as e:
        code = main(argv)
        raise SystemExit(code)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "".join(err)


def test_start_state_is_stated(start_dir):
    from exudyn_rotor.machine.cli import start_state
    s = json.loads((start_dir / "summary.json").read_text())
    assert s["state_at_end"] == "accelerating"          # 0.08 s is not a whole start
    t = np.linspace(0, 1, 101)
    assert start_state(t, 1490 + 0 * t, 1500)[0] == "steady"
    assert start_state(t, 0 * t, 1500)[0] == "stalled"
    assert start_state(t, 1500 - 300 * t, 1500)[0] == "decelerating"


def test_start_from_an_initial_displacement(tmp_path):
    """--q0 NODE.DOF:VALUE[,...]: the start begins at rest from that paper-coordinate
    displacement (start.npz's first row; numpy engine), recorded in summary.json, and the
    rotor then vibrates laterally (an undeformed DOL start leaves it straight)."""
    from exudyn_rotor.model.schema import dof_index
    out = tmp_path / "q0"
    assert main(["start", BUNDLED, "--supply", "dol", "--duration", "0.005", "--engine", "numpy",
                 "--q0", "8.v:1e-5,8.w:5e-6", "--q0", "8.theta:-2e-6", "--out", str(out)]) == 0
    d = np.load(out / "start.npz")
    q0 = np.zeros(d["q"].shape[1])
    q0[[dof_index(8, "v"), dof_index(8, "w"), dof_index(8, "theta")]] = 1e-5, 5e-6, -2e-6
    assert np.max(np.abs(d["q"][0] - q0)) == 0.0
    v = d["q"][:, dof_index(8, "v")]
    assert np.max(np.abs(v - v[0])) > 1e-7                 # released: it moves
    s = json.loads((out / "summary.json").read_text())
    assert s["initial_displacement"] == {"8.v": 1e-5, "8.w": 5e-6, "8.theta": -2e-6}


@pytest.mark.parametrize("q0, words", [
    ("8.v", "entry is '8.v'"), ("x.v:1e-5", "node is 'x'"), ("19.v:1e-5", "nodes 1..18"),
    ("8.q:1e-5", "DOF is 'q'"), ("8.v:abc", "not a number"), ("8.v:nan", "finite"),
    ("8.v:0.5", "<= 0.01 m"), ("8.psi:-0.02", "<= 0.01 rad"), ("8.v:1e-5,8.v:2e-5", "twice"),
    ("8.v:1e-5,", "entry is ''"),
])
def test_bad_q0_one_line_exit_2(q0, words, tmp_path, capsys):
    code = main(["start", BUNDLED, "--supply", "dol", "--duration", "0.005", "--engine", "numpy",
                 "--q0", q0, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--q0" in err[0] and words in err[0], err
    assert not (tmp_path / "x").exists()


def test_q0_refused_by_exudyn_linear(tmp_path, capsys):
    code = main(["start", BUNDLED, "--supply", "dol", "--duration", "0.005", "--q0", "8.v:1e-5",
                 "--out", str(tmp_path / "x")])        # default engine: exudyn-linear
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--q0" in err[0] and "exudyn-linear" in err[0], err
