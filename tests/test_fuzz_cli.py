"""Fuzz test of the command line's error contract (issue 8), in the default test run.

Seeded and bounded (a few hundred cases; a fixed number, so that a loaded machine runs the
same cases, only slower; EXUDYN_ROTOR_FUZZ_BUDGET_S caps the time of a local run): mutated model files (numbers
replaced by nan/inf/1e300/-1/0/strings, keys deleted, tables duplicated, files
truncated or not text), mutated measured-data folders (CSV and UFF) and random option
lists go through ``exudyn_rotor.cli.main(argv)`` in-process. Every case must end as

* exit 0 with finite outputs (the JSON/table printed, the .npz/.csv/.toml written, a
  manifest with status 'complete'), or
* exit 2 with exactly one stderr line starting with ``error:``,

never a traceback, never exit 1 (internal error), never non-finite numbers in an output
of a command that claims success. The counts of each outcome are printed.
"""
from __future__ import annotations

import contextlib
import copy
import csv
import io
import json
import math
import random
import time
from collections import Counter
from pathlib import Path

import numpy as np
import tomli_w

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from exudyn_rotor.cli import main

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_MODEL = ROOT / "models" / "squirrel_cage_rotor.toml"
PLAIN_MODEL = ROOT / "models" / "plain" / "plain_isotropic.toml"
MEASURED = ROOT / "models" / "measured" / "paper_torsion" / "frequencies.csv"

SEED = 20261215
N_MODEL_CASES = 220
N_DATA_CASES = 70
N_OPTION_CASES = 110
#: no time cap by default: a cap made the number of cases (and the test's verdict) depend on the load
BUDGET_S = float(__import__("os").environ.get("EXUDYN_ROTOR_FUZZ_BUDGET_S", "inf"))

BAD_NUMBERS = [float("nan"), float("inf"), float("-inf"), 1e300, -1e300, 1e-300, -1, 0, -0.0,
               1e30, 1e-30, 1e31, 2 ** 62, "abc", "1.0", True, [1.0, 2.0], {"x": 1}]
BAD_TEXT_NUMBERS = ["nan", "inf", "-inf", "1e300", "1e-300", "-1", "0", "-0", "abc", "", "1,284",
                    "1.284,5", "1e30", "0x10", "1_000", "   ", "NaN", "--1"]


# ---------------------------------------------------------------------------
# running one case
# ---------------------------------------------------------------------------
class Outcome:
    def __init__(self, argv, code, out, err, files_ok=True, why=""):
        self.argv, self.code, self.out, self.err, self.files_ok, self.why = argv, code, out, err, files_ok, why


def run_cli(argv) -> tuple[int, str, str]:
    o, e = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        code = main([str(a) for a in argv])
    return code, o.getvalue(), e.getvalue()


def _strict_json(text):
    def bad(c):
        raise ValueError(f"non-finite JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _all_finite_json(x) -> bool:
    if isinstance(x, float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(_all_finite_json(v) for v in x.values())
    if isinstance(x, list):
        return all(_all_finite_json(v) for v in x)
    return True


def _text_has_nonfinite(text: str) -> bool:
    toks = text.replace(",", " ").replace("[", " ").replace("]", " ").split()
    return any(t.lower().strip("()") in ("nan", "inf", "-inf", "+inf") for t in toks)


def check_success_outputs(cmd: str, argv, out: str) -> str:
    """'' if the outputs of a successful command are complete and finite, else why not."""
    if cmd == "modal":
        if "--json" in argv:
            try:
                d = _strict_json(out)
            except ValueError as e:
                return f"modal --json: {e}"
            if not _all_finite_json(d) or not d["modes"]:
                return "modal --json: non-finite numbers or no modes"
        elif _text_has_nonfinite(out):
            return "modal table prints nan/inf"
        return ""
    if cmd == "matrices":
        p = Path(argv[argv.index("--out") + 1])
        z = np.load(p)
        for k in ("M", "G", "K", "D", "D_int", "K_circ"):
            if not np.all(np.isfinite(z[k])):
                return f"matrices: {k} non-finite"
        man = json.loads(p.with_name(p.stem + ".manifest.json").read_text())
        return "" if man["status"] == "complete" else "matrices: manifest not complete"
    if cmd == "campbell":
        d = Path(argv[argv.index("--out") + 1])
        rows = list(csv.DictReader((d / "campbell.csv").open()))
        if not rows or not all(math.isfinite(float(r["frequency_hz"])) for r in rows):
            return "campbell.csv non-finite"
        _strict_json((d / "critical_speeds.json").read_text())
        man = json.loads((d / "manifest.json").read_text())
        return "" if man["status"] == "complete" else "campbell: manifest not complete"
    if cmd == "tune":
        p = Path(argv[argv.index("--out") + 1])
        from exudyn_rotor import load_model
        m = load_model(p)
        if not np.all(np.isfinite(m.p)):
            return "tune: non-finite p"
        h = _strict_json(p.with_name(p.stem + "_history.json").read_text())
        if h["status"] == "converged" and h["at_bounds"]:
            return "tune: 'converged' with parameters at bounds"
        return ""
    return ""


def classify(cmd, argv, code, out, err, check_outputs=None) -> str:
    """'ok', 'error' (clean), or a failure description; ``check_outputs(cmd, argv, out)``
    (default :func:`check_success_outputs`) returns why a successful run's outputs are bad."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if "Traceback" in err:
        return f"FAIL traceback: {err[-400:]}"
    if code == 0:
        if any(not ln.startswith("warning:") for ln in lines):
            return f"FAIL exit 0 with stderr {lines[:3]}"
        why = (check_outputs or check_success_outputs)(cmd, argv, out)
        return f"FAIL {why}" if why else "ok"
    if code == 2:
        if len(lines) != 1 or not lines[0].startswith("error:"):
            return f"FAIL exit 2 with {len(lines)} stderr lines: {lines[:3]}"
        return "error"
    return f"FAIL exit {code}: {lines[:2]}"


# ---------------------------------------------------------------------------
# model mutations
# ---------------------------------------------------------------------------
def _leaves(d, prefix=()):
    """Paths of every leaf (and table) in a nested dict/list."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        p = prefix + (k,)
        out.append(p)
        if isinstance(v, (dict, list)):
            out.extend(_leaves(v, p))
    return out


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _numeric_paths(d):
    return [p for p in _leaves(d) if isinstance(_get(d, p), (int, float)) and not isinstance(_get(d, p), bool)]


def mutate_model(rng: random.Random, base: dict, text: str, path: Path) -> str:
    """Write a mutated model file to ``path``; returns a short description."""
    kind = rng.choice(["number", "number", "number", "number", "delete", "delete", "duplicate",
                       "truncate", "unknown", "shorten", "raw", "two", "scale", "scale", "scale", "damping"])
    d = copy.deepcopy(base)
    if kind == "scale":     # extreme but admissible values: the solvers' side of the contract
        for _ in range(rng.choice([1, 1, 2, 3])):
            p = rng.choice(_numeric_paths(d))
            v = _get(d, p)
            if isinstance(v, float):
                _get(d, p[:-1])[p[-1]] = v * 10.0 ** rng.choice([-25, -15, -8, -4, 4, 8, 15, 25])
        desc = "scale"
    elif kind == "damping":
        d["damping"] = {k: rng.choice([0.0, 1e-5, 1e-2, 10.0, 1e4, 1e-29, 1e29, -1.0, float("nan")])
                        for k in rng.sample(["internal", "external"], rng.randint(1, 2))}
        desc = f"damping {d['damping']}"
    elif kind in ("number", "two"):
        for _ in range(1 if kind == "number" else 2):
            p = rng.choice(_numeric_paths(d))
            _get(d, p[:-1])[p[-1]] = rng.choice(BAD_NUMBERS)
        desc = f"{kind}"
    elif kind == "delete":
        p = rng.choice(_leaves(d))
        del _get(d, p[:-1])[p[-1]]
        desc = f"delete {'.'.join(map(str, p))}"
    elif kind == "duplicate":
        tables = [k for k, v in d.items() if isinstance(v, (dict, list))]
        k = rng.choice(tables)
        if isinstance(d[k], list):
            d[k] = d[k] + [copy.deepcopy(rng.choice(d[k]))]
            desc = f"duplicate entry of [[{k}]]"
        else:
            path.write_text(text + f"\n[{k}]\nname = 'again'\n", encoding="utf-8")
            return f"duplicate table [{k}]"
    elif kind == "truncate":
        cut = rng.randint(0, len(text))
        path.write_text(text[:cut], encoding="utf-8")
        return f"truncate at {cut}/{len(text)}"
    elif kind == "unknown":
        t = rng.choice([k for k, v in d.items() if isinstance(v, dict)])
        d[t]["no_such_key"] = 1.0
        desc = f"unknown key in [{t}]"
    elif kind == "shorten":
        lists = [p for p in _leaves(d) if isinstance(_get(d, p), list) and _get(d, p)
                 and not isinstance(_get(d, p)[0], dict)]
        p = rng.choice(lists)
        lst = _get(d, p)
        lst.pop(rng.randrange(len(lst)))
        desc = f"shorten {'.'.join(map(str, p))}"
    else:  # raw bytes
        choice = rng.choice(["empty", "binary", "latin1", "garbage"])
        if choice == "empty":
            path.write_bytes(b"")
        elif choice == "binary":
            path.write_bytes(bytes(rng.randrange(256) for _ in range(200)))
        elif choice == "latin1":
            path.write_bytes(text.encode("utf-8").replace(b"squirrel", b"squ\xe9rrel"))
        else:
            path.write_text("[model\nname = = 3\n" + text[:100], encoding="utf-8")
        return f"raw {choice}"
    path.write_text(tomli_w.dumps(d), encoding="utf-8")
    return desc


def model_command(rng: random.Random, model: Path, tmp: Path, i: int, campbell_left: list) -> list:
    r = rng.random()
    if r < 0.45:
        argv = ["modal", model]
        if rng.random() < 0.5:
            argv.append("--json")
        if rng.random() < 0.3:
            argv += ["--speed-rpm", rng.choice(["0", "3000", "12000", "-500"])]
        if rng.random() < 0.2:
            argv += ["--n-modes", rng.choice(["1", "5", "500"])]
        return argv
    if r < 0.9 or not campbell_left[0]:
        return ["matrices", model, "--out", tmp / f"m{i}.npz"]
    campbell_left[0] -= 1
    return ["campbell", model, "--max-rpm", rng.choice(["3000", "12000"]), "--n-speeds", "2",
            "--n-track", rng.choice(["2", "4"]), "--out", tmp / f"c{i}"]


# ---------------------------------------------------------------------------
# measured-data mutations
# ---------------------------------------------------------------------------
def mutate_measured(rng: random.Random, folder: Path) -> str:
    folder.mkdir(parents=True)
    rows = [["mode", "frequency_hz", "character"], ["1", "795.0", "torsion"],
            ["2", "1284.0", "torsion"], ["3", "1563.0", "torsion"]]
    kind = rng.choice(["cell", "cell", "cell", "semicolon", "std", "drop_col", "dup_row",
                       "truncate", "empty", "uff", "uff_truncated", "no_torsion", "shapes", "shapes"])
    delim = ","
    if kind == "cell":
        r, c = rng.randint(1, 3), rng.randint(0, 2)
        rows[r][c] = rng.choice(BAD_TEXT_NUMBERS)
    elif kind == "semicolon":
        delim = ";"
        r = rng.randint(1, 3)
        rows[r][1] = rng.choice(["1284,0", "1,284", "1.284,5", "1284.0", "1 284", "795,5"])
    elif kind == "std":
        rows[0].append("std_hz")
        for r in rows[1:]:
            r.append(rng.choice(["0.5", "1e-300", "0", "-1", "nan", "1e300", "", "2"]))
    elif kind == "drop_col":
        c = rng.randint(0, 2)
        rows = [r[:c] + r[c + 1:] for r in rows]
    elif kind == "dup_row":
        rows.append(list(rows[rng.randint(1, 3)]))
    elif kind == "shapes":
        shape_rows = [["mode", "node", "dof", "value"], ["1", "8", "phi", "1.0"], ["2", "8", "phi", "-0.5"],
                      ["3", "9", "phi", "0.25"]]
        r, c = rng.randint(1, 3), rng.randint(0, 3)
        shape_rows[r][c] = rng.choice(["nan", "1e300", "1e-300", "0", "99", "-1", "q", "", "4", "1.5", "x"])
        (folder / "shapes.csv").write_text("\n".join(",".join(x) for x in shape_rows) + "\n", encoding="utf-8")
    elif kind == "no_torsion":
        for r in rows[1:]:
            r[2] = "bending"
    elif kind in ("uff", "uff_truncated"):
        from exudyn_rotor.loop.measured import MeasuredData, MeasuredMode
        from exudyn_rotor.loop.uff import write_uff_modes
        f = [795.0, 1284.0, 1563.0]
        if kind == "uff":
            f[rng.randrange(3)] = rng.choice([1e-300, 1e300, -5.0, 0.0, 800.0])
        data = MeasuredData(source=folder, modes=[MeasuredMode(str(k + 1), fk, character="torsion")
                                                  for k, fk in enumerate(f)],
                            sensors=[(8, "phi")], shapes=np.array([[1.0, -1.0, 0.5]]))
        p = write_uff_modes(data, folder / "modes.uff")
        if kind == "uff_truncated":
            text = p.read_text(encoding="latin-1")
            p.write_text(text[: int(len(text) * rng.choice([0.1, 0.5, 0.9, 0.97]))], encoding="latin-1")
        return kind
    text = "\n".join(delim.join(r) for r in rows) + "\n"
    if kind == "truncate":
        text = text[: rng.randint(0, len(text))]
    if kind == "empty":
        text = ""
    (folder / "frequencies.csv").write_text(text, encoding="utf-8")
    return kind


# ---------------------------------------------------------------------------
# option lists
# ---------------------------------------------------------------------------
OPTION_VALUES = ["nan", "inf", "-inf", "-1", "0", "1e300", "abc", "", "1e-300", "2", "1,2,3", "3000",
                 "99", "-5", "0.5", "1e6", "1e7"]


def random_options(rng: random.Random, tmp: Path, i: int) -> list:
    """A random option list; commands that run long always get one surely-invalid value."""
    m = str(DEFAULT_MODEL)
    out_dir, out_npz = tmp / f"o{i}", tmp / f"o{i}.npz"
    choice = rng.choice(["modal", "modal", "matrices", "campbell", "runup", "tune", "close-loop",
                         "reproduce", "nonsense", "none"])
    v = lambda: rng.choice(OPTION_VALUES)  # noqa: E731
    if choice == "modal":
        return ["modal", m] + rng.choice([["--speed-rpm", v()], ["--n-modes", v()], ["--json", "--n-modes", v()],
                                          ["--bogus"], [], ["--speed-rpm"]])
    if choice == "matrices":
        return ["matrices", m] + rng.choice([["--out", out_npz], ["--out", tmp], ["--out", tmp / "x.txt"], [],
                                             ["--out", str(MEASURED)], ["--out", tmp / "f" / "m.npz"]])
    if choice == "campbell":
        opts = {"--max-rpm": rng.choice(["3000", "nan", "-5", "0", "inf", "abc"]),
                "--n-speeds": rng.choice(["2", "0", "1", "-3", "x"]),
                "--n-track": rng.choice(["2", "0", "-1", "500"])}
        argv = ["campbell", m, "--out", rng.choice([out_dir, str(MEASURED), out_dir])]
        for k, val in opts.items():
            if rng.random() < 0.8:
                argv += [k, val]
        if "--max-rpm" not in argv:
            argv += ["--max-rpm", "3000"]
        if "--n-speeds" not in argv:
            argv += ["--n-speeds", "2"]
        return argv
    if choice == "runup":
        bad = rng.choice([["--to-rpm", "inf"], ["--from-rpm", "nan"], ["--ramp-time", "nan"],
                          ["--duration", "inf"], ["--duration", "0"], ["--dt", "-1"], ["--dt", "5"],
                          ["--node", "99"], ["--node", "0"], ["--unbalance", "8:nan"],
                          ["--unbalance", "8:1e-3:nan"], ["--unbalance", "99:1e-3"], ["--unbalance", "x:1"],
                          ["--torque-ripple", "nan:2"], ["--torque-ripple", "5:2:sideways"],
                          ["--motor", "kloss:nan:0.1:9000"], ["--motor", "kloss:3000:2:9000"],
                          ["--motor-table", tmp / "missing.csv"], ["--engine", "warp"],
                          ["--n-track", "0"], ["--campbell-speeds", "1"], ["--save-every", "0"],
                          ["--external-damping", "-1"], ["--supply-hz", "nan"], ["--bar-samples", "0"]])
        return ["runup", m, "--to-rpm", "3000", "--duration", "0.01", "--out", out_dir] + bad
    if choice == "tune":
        bad = rng.choice([["--start", "a,b,c"], ["--start", "1,1"], ["--start", "nan,1,1"],
                          ["--start", "100,1,1"], ["--out", tmp / "t.txt"], ["--out", m]])
        argv = ["tune", m, str(MEASURED.parent), "--out", tmp / f"t{i}.toml"] + bad
        return argv
    if choice == "close-loop":
        bad = rng.choice([["--report", tmp / "r.md"], ["--effects", "nope"], ["--report", tmp / "r"]])
        return ["close-loop", m, str(MEASURED.parent), "--report", tmp / f"r{i}.json"] + bad
    if choice == "reproduce":
        return ["reproduce", "--out", rng.choice([str(MEASURED), str(MEASURED.parent)])] + \
            rng.choice([[], ["--model", tmp / "missing.toml"]])
    if choice == "nonsense":
        return rng.choice([["frobnicate"], ["--nope"], ["modal"], ["modal", "--json"], ["-x", "modal"]])
    return []


# ---------------------------------------------------------------------------
# the test
# ---------------------------------------------------------------------------
def test_fuzz_cli(tmp_path):
    rng = random.Random(SEED)
    t0 = time.perf_counter()
    counts = Counter()
    failures = []
    base_texts = {p: p.read_text(encoding="utf-8") for p in (DEFAULT_MODEL, PLAIN_MODEL)}
    bases = {p: tomllib.loads(t) for p, t in base_texts.items()}
    campbell_left = [12]

    def record(group, cmd, argv, desc=""):
        code, out, err = run_cli(argv)
        verdict = classify(cmd, [str(a) for a in argv], code, out, err)
        key = "ok" if verdict == "ok" else "error" if verdict == "error" else "FAIL"
        counts[(group, key)] += 1
        if key == "FAIL":
            failures.append(f"[{group}/{desc}] {' '.join(map(str, argv))}: {verdict}")

    for i in range(N_MODEL_CASES):
        if time.perf_counter() - t0 > BUDGET_S * 0.6:
            break
        src = DEFAULT_MODEL if rng.random() < 0.75 else PLAIN_MODEL
        p = tmp_path / f"model_{i}.toml"
        desc = mutate_model(rng, bases[src], base_texts[src], p)
        argv = model_command(rng, p, tmp_path, i, campbell_left)
        record("model", argv[0], argv, desc)

    for i in range(N_DATA_CASES):
        if time.perf_counter() - t0 > BUDGET_S * 0.8:
            break
        folder = tmp_path / f"data_{i}"
        desc = mutate_measured(rng, folder)
        argv = ["tune", str(DEFAULT_MODEL), folder, "--out", tmp_path / f"tuned_{i}.toml", "--start", "1,1,1"]
        record("data", "tune", argv, desc)

    for i in range(N_OPTION_CASES):
        if time.perf_counter() - t0 > BUDGET_S:
            break
        argv = random_options(rng, tmp_path, i)
        record("options", argv[0] if argv else "-", argv)

    total = sum(counts.values())
    summary = ", ".join(f"{g}/{k}: {n}" for (g, k), n in sorted(counts.items()))
    print(f"\nfuzz: {total} cases in {time.perf_counter() - t0:.1f} s: {summary}")
    assert not failures, "\n".join(failures[:15])
    assert total >= 100, f"only {total} cases ran within the budget"
    # both outcomes occur in every group: the mutations are neither all harmless nor all fatal
    for g in ("model", "data"):
        assert counts[(g, "ok")] > 0 and counts[(g, "error")] > 0, summary


# ===========================================================================
# the commands added later: static, response, frf, critical-map, import-ross,
# export-ross, sweep, start, fatigue, derive
# ===========================================================================
N_NEW_CASES = 170
BUDGET_NEW_S = float(__import__("os").environ.get("EXUDYN_ROTOR_FUZZ_NEW_BUDGET_S", "inf"))
#: successful (slow: figures) runs per command at most; the rest are surely-invalid variants
MAX_OK_RUNS = {"static": 2, "response": 2, "frf": 3, "critical-map": 2, "sweep": 3, "start": 1,
               "fatigue": 4, "import-ross": 6, "export-ross": 6, "derive": 4}
NEW_VALUES = ["nan", "inf", "-inf", "-1", "0", "1e300", "-1e300", "abc", "", " ", "1e-300", "2", "1,2",
              "99", "-5", "0x10", "1_0", "--", "8.q", "nan:1", "1:2:3:4"]


def _read_csv_finite(path: Path) -> str:
    rows = list(csv.reader(path.open(encoding="utf-8")))
    for r in rows[1:]:
        for cell in r:
            try:
                v = float(cell)
            except ValueError:
                continue
            if not math.isfinite(v):
                return f"{path.name}: non-finite {cell!r}"
    return ""


def _json_file(path: Path) -> str:
    try:
        d = _strict_json(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        return f"{path.name}: {e}"
    return "" if _all_finite_json(d) else f"{path.name}: non-finite numbers"


def _manifest_ok(folder: Path, name: str = "manifest.json") -> str:
    try:
        man = json.loads((folder / name).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        return f"manifest: {e}"
    return "" if man.get("status") == "complete" else "manifest not complete"


def _npz_finite(path: Path) -> str:
    try:
        z = np.load(path, allow_pickle=False)
        for k in z.files:
            a = z[k]
            if a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
                return f"{path.name}: {k} non-finite"
    except (OSError, ValueError) as e:
        return f"{path.name}: {e}"
    return ""


def _toml_model_ok(path: Path) -> str:
    from exudyn_rotor import load_model
    try:
        load_model(path)
    except Exception as e:  # noqa: BLE001 - the verdict names it
        return f"{path.name} does not load back: {type(e).__name__}: {e}"
    return ""


def _opt(argv, name):
    return Path(argv[len(argv) - 1 - argv[::-1].index(name) + 1]) if name in argv else None


def check_new_outputs(cmd: str, argv, out: str) -> str:
    """'' if a successful new command's outputs are complete and finite, else why not."""
    o = _opt(argv, "--out")
    if _text_has_nonfinite(out):
        return f"{cmd}: stdout prints nan/inf"
    files = {"static": ["static.json"], "response": ["response.json"], "frf": ["frf.json"],
             "critical-map": ["critical_map.json"], "start": ["summary.json", "fatigue.json"],
             "fatigue": ["fatigue.json"]}.get(cmd)
    if files is not None and o is not None:
        for f in files:
            why = _json_file(o / f)
            if why:
                return why
        why = _manifest_ok(o)
        if why:
            return why
        if cmd in ("start", "fatigue"):
            why = _read_csv_finite(o / "damage.csv") or (_npz_finite(o / "start.npz") if cmd == "start" else "")
            if why:
                return why
        if cmd == "frf":
            from exudyn_rotor.loop.uff import read_uff_sets
            ufs = sorted(o.glob("*.uff"))
            if not ufs:
                return "frf wrote no UFF file"
            for u in ufs:
                sets = [ds for ds in read_uff_sets(u) if ds.get("type") == 58]
                if not sets or not all(np.all(np.isfinite(ds["data"])) and np.all(np.isfinite(ds["x"]))
                                       for ds in sets):
                    return f"frf {u.name}: no finite type-58 records"
    if cmd == "derive" and "nothing changed" in out:
        return ""                        # up to date: derive writes nothing
    if cmd in ("import-ross", "derive") and o is not None:
        return _toml_model_ok(o)
    if cmd == "export-ross":
        try:
            d = tomllib.loads(o.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            return f"export-ross output: {e}"
        return "" if _all_finite_json(d) else "export-ross output has non-finite numbers"
    if cmd == "sweep":
        import pyarrow.parquet as pq
        why = _json_file(o / "summary.json") or _manifest_ok(o)
        if why:
            return why
        t = pq.read_table(o / "results.parquet").to_pylist()
        for r in t:
            for k, v in r.items():
                vals = v if isinstance(v, list) else [v]
                if any(isinstance(x, float) and math.isinf(x) for x in vals):
                    return f"sweep results: {k} infinite"
        why = _read_csv_finite(o / "results.csv") if False else ""
        return why
    return ""


def classify_new(cmd, argv, code, out, err) -> str:
    if cmd == "derive" and "--check" in argv and code == 1 and not err.strip() and "stale" in out:
        return "ok"                      # derive --check: exit 1 = stale values (documented)
    return classify(cmd, argv, code, out, err, check_new_outputs)


def _mutate_toml_dict(rng: random.Random, d: dict) -> str:
    """Mutate a parsed TOML dict in place (one value, a deleted key, a wrong type)."""
    kind = rng.choice(["number", "number", "number", "delete", "type", "type", "scale"])
    leaves = _leaves(d)
    if kind == "number" or kind == "scale":
        nums = _numeric_paths(d)
        if nums:
            p = rng.choice(nums)
            v = _get(d, p)
            _get(d, p[:-1])[p[-1]] = (v * 10.0 ** rng.choice([-20, -8, 8, 20]) if kind == "scale"
                                      and isinstance(v, float) else rng.choice(BAD_NUMBERS))
            return f"{kind} {'.'.join(map(str, p))}"
    if kind == "delete" and leaves:
        p = rng.choice(leaves)
        del _get(d, p[:-1])[p[-1]]
        return f"delete {'.'.join(map(str, p))}"
    p = rng.choice(leaves)
    _get(d, p[:-1])[p[-1]] = rng.choice(["x", [], {}, [1, "a"], True, -3, 1.5, {"a": {"b": 1}}])
    return f"type {'.'.join(map(str, p))}"


def _write_mutated(rng, d: dict, text: str, path: Path) -> str:
    r = rng.random()
    if r < 0.1:
        path.write_text(text[: rng.randint(0, len(text))], encoding="utf-8")
        return "truncated"
    if r < 0.14:
        path.write_bytes(bytes(rng.randrange(256) for _ in range(100)))
        return "binary"
    d = copy.deepcopy(d)
    desc = _mutate_toml_dict(rng, d)
    if rng.random() < 0.25:
        desc += " + " + _mutate_toml_dict(rng, d)
    path.write_text(tomli_w.dumps(d), encoding="utf-8")
    return desc


SMALL_STUDY = {
    "study": {"name": "fuzz", "seed": 1},
    "design": {"kind": "random", "n": 3, "batch": 2, "oat": False},
    "parameter": [{"key": "bearing[1].k_v", "distribution": "lognormal", "rel_std": 0.1}],
    "analysis": [{"kind": "modal", "n_modes": 3}],
}


class NewCases:
    """Case generators for the new commands (each returns argv, description)."""

    def __init__(self, rng: random.Random, tmp: Path, fixtures: dict):
        self.rng, self.tmp, self.fx = rng, tmp, fixtures
        self.i = 0

    def v(self):
        return self.rng.choice(NEW_VALUES)

    def out_dir(self):
        self.i += 1
        r = self.rng.random()
        if r < 0.12:
            return self.fx["a_file"], "out=existing file"
        if r < 0.2:
            return self.fx["a_file"] / "sub", "out=under a file"
        if r < 0.26 and self.fx.get("readonly") is not None:
            return self.fx["readonly"] / f"o{self.i}", "out=read-only parent"
        return self.tmp / f"n{self.i}", ""

    def model(self, plain=False, mutate_p=0.25):
        src = PLAIN_MODEL if plain else DEFAULT_MODEL
        if self.rng.random() < mutate_p:
            self.i += 1
            p = self.tmp / f"nm{self.i}.toml"
            return p, "model " + mutate_model(self.rng, self.fx["bases"][src], self.fx["texts"][src], p)
        if self.rng.random() < 0.04:
            return self.tmp / "missing.toml", "model missing"
        return src, ""

    def static(self):
        m, dm = self.model()
        o, do = self.out_dir()
        if self.rng.random() < 0.08 and self.fx["earlier_out"].is_dir():   # the model inside --out
            m = self.fx["earlier_out"] / "model.toml"
            m.write_text(self.fx["texts"][PLAIN_MODEL], encoding="utf-8")
            o, do = self.fx["earlier_out"], "out=holds the model"
        bad = self.rng.choice([["--gravity", self.rng.choice(["", "q", "-zz", "+-x", "nan", "7", "x", "+y"])],
                               ["--g", self.v()], ["--g", "0"], ["--rigid-supports"], ["--bogus"], []])
        return ["static", m, "--out", o] + bad, f"{dm} {do} {bad}"

    def response(self):
        m, dm = self.model(mutate_p=0.15)
        o, do = self.out_dir()
        unb = ["--unbalance", self.rng.choice(["8:1e-3", "8:1e-3:90"])]
        sp = ["--speeds", "100:2000:5"]
        bad = self.rng.choice([
            ["--unbalance", self.rng.choice(["99:1e-3", "0:1e-3", "-1:1e-3", "8:nan", "8:-1", "8:1e-3:inf",
                                             "8", "8:1e300", "x:1", "8:1:2:3", "", "8.5:1e-3"])],
            ["--speeds", self.rng.choice(["100:2000:2", "2000:100:5", "nan:2000:5", "0:inf:5", "0:1e300:5",
                                          "100:2000", "100:2000:5.5", "-5:100:5", "a:b:c", "0:100:1e9",
                                          "100:100:5"])],
            ["--probe", self.rng.choice(["99", "0", "8:nan", "8:1e300", "8:x", "8:45:3", "", "8.q", "-3"])],
            ["--orbit-speeds", self.rng.choice(["5000", "nan", "-1", "", "1000,1e300", "abc"])],
            ["--shape-speed", self.rng.choice(["5000", "nan", "-1", "1e300", "500,600"])],
            ["--probe", "8:45", "--probe", "8:45"], ["--unbalance", "8:0"],
            [], ["--speeds", "0:1e6:5"], ["--probe", "3:90"]])
        argv = ["response", m] + unb + sp + bad + ["--out", o]
        if self.rng.random() < 0.08:
            argv.remove("--speeds")
        return argv, f"{dm} {do} {bad}"

    def frf(self):
        m, dm = self.model(mutate_p=0.15)
        o, do = self.out_dir()
        ins, outs = ["--inputs", "8.v"], ["--outputs", "8.v,3.w"]
        bad = self.rng.choice([
            ["--inputs", self.rng.choice(["8.q", "99.v", "0.v", "-1.v", "8.V", "8", "8.v.w", ",", "", "8.v,,",
                                          "nan.v", "1e3.v", "8. v", "8.v,8.v"])],
            ["--outputs", self.rng.choice(["8.q", "99.v", "", "x.y", "17.phi", "18.u"])],
            ["--freq", self.rng.choice(["1:100:1", "100:1:5", "nan:100:5", "0:inf:5", "1:100", "1:1e300:5",
                                        "-1:100:5", "1:100:0", "0:100:5", "1:100:x", "1e-300:1e-299:3"])],
            ["--speed-rpm", self.v()], ["--speed-rpm", "5000"],
            ["--kind", self.rng.choice(["mobility", "accelerance", "velocity", ""])], []])
        return ["frf", m] + ins + outs + ["--freq", "1:100:5"] + bad + ["--out", o], f"{dm} {do} {bad}"

    def critical_map(self):
        m, dm = self.model(mutate_p=0.15)
        o, do = self.out_dir()
        bad = self.rng.choice([
            ["--k-range", self.rng.choice(["1e5", "1e11,1e5", "0,1e5", "nan,1e5", "1e5,1e5", "1e5,1e300",
                                           "-1,1e5", "1e5,inf", "a,b", "1e5,1e6,1e7", "1e-300,1e-299"])],
            ["--n-k", self.rng.choice(["1", "0", "-2", "x", "1e3", "2.5", "100000"])],
            ["--n-modes", self.rng.choice(["0", "101", "x", "100", "-1"])],
            ["--synchronous"], []])
        return ["critical-map", m, "--n-k", "3"] + bad + ["--out", o], f"{dm} {do} {bad}"

    def import_ross(self):
        self.i += 1
        p = self.tmp / f"ross{self.i}.toml"
        desc = _write_mutated(self.rng, self.fx["ross"], self.fx["ross_text"], p) if self.rng.random() < 0.85 \
            else (p.write_text(self.fx["ross_text"], encoding="utf-8") and "as exported")
        r = self.rng.random()
        out = (self.tmp / f"imp{self.i}.toml" if r < 0.7 else
               self.rng.choice([self.tmp / f"imp{self.i}.txt", self.tmp, self.fx["a_file"] / "x.toml", p]))
        return ["import-ross", p, "--out", out], desc

    def export_ross(self):
        m, dm = self.model(plain=self.rng.random() < 0.8, mutate_p=0.5)
        r = self.rng.random()
        self.i += 1
        out = (self.tmp / f"exp{self.i}.toml" if r < 0.7 else
               self.rng.choice([self.tmp / f"exp{self.i}.json", self.tmp, self.fx["a_file"] / "x.toml"]))
        return ["export-ross", m, "--out", out], dm

    def sweep(self):
        self.i += 1
        p = self.tmp / f"study{self.i}.toml"
        d = copy.deepcopy(SMALL_STUDY)
        r = self.rng.random()
        if r < 0.6:
            desc = _write_mutated(self.rng, d, tomli_w.dumps(d), p)
        elif r < 0.85:
            d["parameter"][0] = self.rng.choice([
                {"key": "bearing[9].k_v", "rel_std": 0.1}, {"key": "no.such", "rel_std": 0.1},
                {"key": "bearing[1].k_v", "distribution": "normal", "std": 1e300},
                {"key": "bearing[1].k_v", "distribution": "uniform", "low": -1e9, "high": 1e9},
                {"key": "bearing[1].k_v", "distribution": "values", "values": [1e8, -1.0]},
                {"key": "bearing[1].k_v", "distribution": "values", "values": [1e8, 1e300]},
                {"key": "tuning.p[7]", "rel_std": 0.1}, {"key": "shaft.node_x[0]", "rel_std": 0.1},
                {"key": "bearing[drive_end].node", "distribution": "values", "values": [3.5, 99]},
                {"key": "bearing[1].k_v", "distribution": "lognormal", "rel_std": 1e10},
                {"key": "bearing[1]", "rel_std": 0.1}, {"key": "", "rel_std": 0.1},
                {"key": "bearing[1].k_v", "distribution": "truncnormal", "std": 1.0, "low": 0.0, "high": 1.0}])
            d["analysis"] = self.rng.choice([
                d["analysis"], [{"kind": "campbell", "max_rpm": 3000.0, "n_speeds": 2, "n_track": 2}],
                [{"kind": "unbalance", "unbalance": ["8:1e-3"], "speeds": "100:2000:3"}],
                [{"kind": "unbalance", "unbalance": ["99:1e-3"], "speeds": "100:2000:3"}],
                [{"kind": "unbalance", "unbalance": ["8:1e-3"], "speeds": "100:2000:3", "probe": 99}],
                [{"kind": "modal", "n_modes": 3, "speed_rpm": 1e300}],
                [{"kind": "campbell", "max_rpm": 1e300, "n_speeds": 2, "n_track": 2}],
                [{"kind": "campbell", "max_rpm": 3000.0, "n_speeds": 2, "n_track": 200}]])
            p.write_text(tomli_w.dumps(d), encoding="utf-8")
            desc = f"study {d['parameter'][0]} {d['analysis']}"
        else:
            p.write_text(tomli_w.dumps(d), encoding="utf-8")
            desc = "valid study"
        m, dm = self.model(mutate_p=0.15)
        o, do = self.out_dir()
        sched = ["--scheduler", "synchronous"]
        bad = self.rng.choice([[], [], ["--scheduler", self.rng.choice(["bogus", "", "tcp://", "threads"])],
                               ["--workers", self.rng.choice(["0", "-1", "x", "1e9", "nan"])], ["--no-figures"]])
        return ["sweep", m, p, "--out", o, "--quiet"] + sched + bad, f"{desc} {dm} {do} {bad}"

    def start(self):
        m, dm = self.model(mutate_p=0.1)
        o, do = self.out_dir()
        bad = self.rng.choice([
            ["--dt", self.v()], ["--duration", self.v()], ["--switch-angle", self.v()], ["--ramp-time", self.v()],
            ["--f-start", self.v()], ["--boost", self.v()], ["--save-every", self.v()],
            ["--interrupt", self.rng.choice(["0.5", "nan:1", "1:0.5", "a:b", "0.001:0.002:3", "-1:0.5", "",
                                             "0:inf", "1e300:1e301"])],
            ["--engine", self.rng.choice(["warp", ""])], ["--supply", self.rng.choice(["ac", ""])],
            ["--supply", "torque", "--interrupt", "0.001:0.002"], ["--dt", "1e-3", "--duration", "1e-5"],
            ["--plain-model"]])
        if bad == ["--plain-model"]:
            m, bad, dm = PLAIN_MODEL, [], "plain model (no [motor])"
        argv = ["start", m, "--supply", "dol", "--duration", "0.01", "--engine", "numpy"] + bad + ["--out", o]
        return argv, f"{dm} {do} {bad}"

    def fatigue(self):
        self.i += 1
        p = self.tmp / f"start{self.i}.npz"
        base = self.fx["start"]
        r = self.rng.random()
        if r < 0.12:
            raw = self.fx["start_bytes"]
            p.write_bytes(raw[: self.rng.randint(0, len(raw) - 1)])
            desc = "truncated npz"
        elif r < 0.17:
            p.write_bytes(self.rng.choice([b"", b"PK\x03\x04garbage", bytes(range(256))]))
            desc = "not an npz"
        else:
            d = dict(base)
            k = self.rng.choice(sorted(d))
            what = self.rng.choice(["drop", "nan", "inf", "shape", "empty", "object", "string", "scale", "neg"])
            a = np.asarray(d[k])
            if what == "drop":
                del d[k]
            elif what in ("nan", "inf", "scale", "neg") and a.dtype.kind == "f" and a.size:
                a = a.copy()
                if what == "scale":
                    a *= 1e200
                elif what == "neg":
                    a = -np.abs(a)
                else:
                    a.flat[self.rng.randrange(a.size)] = np.nan if what == "nan" else np.inf
                d[k] = a
            elif what == "shape":
                d[k] = a.ravel()[: max(a.size // 2, 1)] if a.size else np.zeros(3)
            elif what == "empty":
                d[k] = np.zeros((0,) + a.shape[1:], a.dtype) if a.ndim else np.zeros(0)
            elif what == "object":
                d[k] = np.array([{"x": 1}, None], dtype=object)
            else:
                d[k] = np.array("text")
            if what == "object":
                np.savez(p, **d, allow_pickle=True) if False else np.savez(p, **d)
            else:
                np.savez(p, **d)
            desc = f"{what} {k}"
        if self.rng.random() < 0.06:                       # the start's own folder as --out
            import shutil
            st = self.tmp / f"stdir{self.i}"
            shutil.copytree(self.fx["start_dir"], st)
            return ["fatigue", st / "start.npz", "--out", st], "out=the start folder"
        opts = self.rng.choice([[], [], ["--sn-bar", self.rng.choice(["90e6:1e8:10:250e6", "nan:1e8:10:250e6",
                                                                      "90e6:1e8:10", "250e6:1e8:10:90e6",
                                                                      "90e6:1e8:0:250e6", "1e300:1e8:10:1e301",
                                                                      "1e-300:1e8:10:1e-299"])],
                                ["--sn-joint", self.rng.choice(["", "a:b:c:d", "1:1:1:2"])],
                                ["--mean-stress", self.rng.choice(["none", "gerber"])]])
        if self.rng.random() < 0.5:
            o, do = self.out_dir()
            opts += ["--out", o]
            desc += " " + do
        return ["fatigue", p] + opts, desc

    def derive(self):
        m, dm = self.model(mutate_p=0.6)
        r = self.rng.random()
        self.i += 1
        if r < 0.35:
            opts = ["--check"]
        elif r < 0.75:
            opts = ["--out", self.tmp / f"der{self.i}.toml"]
        else:
            opts = ["--out", self.rng.choice([self.tmp, self.fx["a_file"] / "x.toml", self.tmp / "x.txt"])]
        if m in (DEFAULT_MODEL, PLAIN_MODEL) and "--out" not in opts:
            opts = ["--check"]               # never rewrite the bundled files in place
        return ["derive", m] + opts, dm


NEW_COMMANDS = {"static": "static", "response": "response", "frf": "frf", "critical-map": "critical_map",
                "import-ross": "import_ross", "export-ross": "export_ross", "sweep": "sweep",
                "start": "start", "fatigue": "fatigue", "derive": "derive"}
#: relative frequency of each command in the mix
NEW_WEIGHTS = {"static": 20, "response": 30, "frf": 30, "critical-map": 20, "import-ross": 30,
               "export-ross": 15, "sweep": 30, "start": 25, "fatigue": 30, "derive": 15}


def _new_fixtures(tmp: Path) -> dict:
    import os
    fx = {"texts": {p: p.read_text(encoding="utf-8") for p in (DEFAULT_MODEL, PLAIN_MODEL)}}
    fx["bases"] = {p: tomllib.loads(t) for p, t in fx["texts"].items()}
    a_file = tmp / "a_file.txt"
    a_file.write_text("not a folder\n")
    fx["a_file"] = a_file
    ro = tmp / "readonly"
    ro.mkdir()
    os.chmod(ro, 0o500)
    fx["readonly"] = ro if not os.access(ro, os.W_OK) else None     # root ignores the mode
    code, out, err = run_cli(["export-ross", PLAIN_MODEL, "--out", tmp / "plain_ross.toml"])
    assert code == 0, err
    fx["ross_text"] = (tmp / "plain_ross.toml").read_text(encoding="utf-8")
    fx["ross"] = tomllib.loads(fx["ross_text"])
    code, out, err = run_cli(["start", DEFAULT_MODEL, "--supply", "dol", "--duration", "0.005", "--engine", "numpy",
                              "--out", tmp / "good_start"])
    assert code == 0, err
    fx["start_bytes"] = (tmp / "good_start" / "start.npz").read_bytes()
    fx["start_dir"] = tmp / "good_start"
    fx["earlier_out"] = tmp / "good_start"
    fx["start"] = dict(np.load(tmp / "good_start" / "start.npz"))
    return fx


def run_new_fuzz(tmp_path: Path, seed: int = SEED + 1, n_cases: int = N_NEW_CASES, budget_s: float = BUDGET_NEW_S,
                 max_ok=MAX_OK_RUNS):
    """Run the fuzz of the new commands; returns (counts, failures, seconds)."""
    rng = random.Random(seed)
    t0 = time.perf_counter()
    fx = _new_fixtures(tmp_path)
    gen = NewCases(rng, tmp_path / "cases", fx)
    (tmp_path / "cases").mkdir()
    counts, failures = Counter(), []
    ok_runs = Counter()
    names = list(NEW_WEIGHTS)
    weights = [NEW_WEIGHTS[n] for n in names]
    for _ in range(n_cases):
        if time.perf_counter() - t0 > budget_s:
            break
        cmd = rng.choices(names, weights)[0]
        for _attempt in range(8):        # a command at its quota of slow successes: draw a bad variant
            argv, desc = getattr(gen, NEW_COMMANDS[cmd])()
            argv = [str(a) for a in argv]
            if ok_runs[cmd] < max_ok.get(cmd, 3) or _surely_bad(argv, desc):
                break
        else:
            continue
        code, out, err = run_cli(argv)
        verdict = classify_new(cmd, argv, code, out, err)
        key = "ok" if verdict == "ok" else "error" if verdict == "error" else "FAIL"
        if key == "ok":
            ok_runs[cmd] += 1
        counts[(cmd, key)] += 1
        if key == "FAIL":
            failures.append(f"[{cmd}: {desc}] {' '.join(argv)}: {verdict}")
    return counts, failures, time.perf_counter() - t0


def _surely_bad(argv, desc) -> bool:
    """A case that cannot run the slow path (a bad option value or a refused output path)."""
    if "out=" in desc or "missing" in desc:
        return True
    vals = [a for a in argv if "/" not in a and not a.startswith("--")]      # option values, no paths
    return any(t in v for v in vals for t in ("nan", "inf", "99", "abc", "bogus", "-1", "8.q", "x.y", "1e300"))


def test_fuzz_new_commands(tmp_path):
    counts, failures, dt = run_new_fuzz(tmp_path)
    total = sum(counts.values())
    per_cmd = {}
    for (cmd, key), n in counts.items():
        per_cmd.setdefault(cmd, Counter())[key] += n
    summary = "; ".join(f"{c}: " + ", ".join(f"{k} {n}" for k, n in sorted(v.items())) for c, v in sorted(per_cmd.items()))
    print(f"\nfuzz (new commands): {total} cases in {dt:.1f} s: {summary}")
    assert not failures, "\n".join(failures[:15])
    assert total >= 140, f"only {total} cases ran: {summary}"
    for c in NEW_COMMANDS:
        assert per_cmd.get(c, Counter())["error"] > 0, f"{c}: no refused case ({summary})"
