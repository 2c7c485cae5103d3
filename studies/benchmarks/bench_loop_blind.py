"""Blind benchmark of ``close-loop`` (issue 9): seeded cases the project has never seen.

The generator (``studies/benchmarks/blind/``) shares no code with ``exudyn_rotor.loop.synthetic``
or the effect library: its true physics is ``tests/independent_model.py`` with every effect
applied to the matrices (Timoshenko element, pedestals, flexible rings, refined mesh of its
own), with its own sensor sets, visibility of modes, noise model, p offsets and effect
magnitudes. Each case is a measured-data folder (frequencies.csv [+ shapes.csv]) and a truth
record kept outside it. The benchmark runs the public close-loop pipeline on every folder,
as ``exudyn-rotor close-loop`` does (load_model, load_measured, diagnose, build_report), and
prints per case class and per kind: cases, cases above the noise, right verdict %, right
effect(s) %, false claims, median RMS error before/after, after/noise, time (median, max);
then the false-claim rate on noise-only and out-of-library data. "Right" is defined in
``blind/grading.py`` as issue 9's targets define it; a broken-bar position that the case's data
cannot fix (judged by the generator's own physics, ``blind/identifiability.py``, cached in
WORK/grading_cache) is graded by side, size and the report's "position not determined"
note, and the strict judgement is kept beside it.

Run:  OPENBLAS_NUM_THREADS=1 python studies/benchmarks/bench_loop_blind.py \
          [--n-cases 170] [--seed 9] [--classes single,pairs] [--jobs 2] [--out res.json]
"""
from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import json
import multiprocessing
import shutil
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from blind import generator, grading

MAX_JOBS = 2


def run_case(folder: str, model_path: str) -> dict:
    """The close-loop pipeline on one folder (in a worker process); never raises."""
    from exudyn_rotor.blas import limit_blas_threads
    limit_blas_threads()
    from exudyn_rotor.loop.diagnosis import diagnose
    from exudyn_rotor.loop.measured import load_measured
    from exudyn_rotor.loop.report import build_report
    from exudyn_rotor.model.loader import load_model
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        model = load_model(model_path)
        data = load_measured(folder, n_nodes=model.n_nodes)
        d = diagnose(model, data, progress=False)
        rep = build_report(d)
    except Exception as e:  # noqa: BLE001 - a failing case is a result of the benchmark, not a crash
        return {"verdict": "error", "error": f"{type(e).__name__}: {e}".splitlines()[0][:300],
                "time_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
    eb, ea = rep["error_before"], rep["error_after"]
    small = {k: rep.get(k) for k in ("verdict", "chosen_effect", "effect_parameters", "effects",
                                     "localisation")}
    small["diagnostics"] = {"chosen_choice": rep["diagnostics"].get("chosen_choice"),
                            "localisation": rep["diagnostics"].get("localisation"),
                            # what the report says about a broken-bar group's position (the
                            # grader's identifiability-aware rule reads it)
                            "position_notes": [m for m in rep["diagnostics"].get("messages") or []
                                               if isinstance(m, str) and "broken-bar" in m]}
    return {"verdict": rep["verdict"], "report": small,
            "error_before": None if eb["rms_rel"] is None else 100.0 * eb["rms_rel"],
            "error_after": None if ea["rms_rel"] is None else 100.0 * ea["rms_rel"],
            "after_per_mode": [{k: pm[k] for k in ("measured", "f_model", "f_measured")}
                               for pm in ea["per_mode"]],
            "time_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def parse_args(argv=None):
    from exudyn_rotor.options import choice_list, int_range
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-cases", type=int_range(1, 100000, "a number of cases"), default=170,
                    help="number of cases over all selected classes (default 170)")
    ap.add_argument("--seed", type=int_range(0, 2**31 - 1, "a seed"), default=9,
                    help="seed of the case draw (default 9)")
    ap.add_argument("--classes", type=choice_list(generator.CLASSES),
                    default=list(generator.CLASSES),
                    help="comma-separated case classes (default all: "
                         + ",".join(generator.CLASSES) + ")")
    ap.add_argument("--jobs", type=int_range(1, MAX_JOBS, f"1..{MAX_JOBS} workers"), default=2,
                    help=f"worker processes (default 2, at most {MAX_JOBS}: the machines have 2 cores)")
    ap.add_argument("--out", default=None,
                    help="per-case results: .csv (one row per case) or .json (cases, truth, "
                         "tables); default none")
    ap.add_argument("--work", default=None,
                    help="folder for the generated cases (kept; cases/ and truth/); default a "
                         "temporary folder, removed at the end")
    ap.add_argument("--model", default=None, help="rotor model .toml (default: the bundled rotor)")
    ap.add_argument("--regrade", default=None, metavar="OUT.json|WORK",
                    help="print the tables of a stored --out JSON, or of the finished cases of a "
                         "--work folder, again (no loop run)")
    ap.add_argument("--resume", action="store_true",
                    help="with --work: skip the cases already in WORK/results.jsonl")
    ap.add_argument("--generate-only", action="store_true",
                    help="only write the case folders and truth records (needs --work)")
    return ap.parse_args(argv)


def write_out(path: Path, rows, truths, text: str, results=None) -> None:
    from exudyn_rotor.results.output import atomic_file
    with atomic_file(path) as tmp:
        if path.suffix.lower() == ".csv":
            import csv
            keys = list(rows[0]) + sorted({k for r in rows for k in r} - set(rows[0]))
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.DictWriter(fh, fieldnames=keys)
                w.writeheader()
                w.writerows(rows)
        else:
            tmp.write_text(json.dumps({"tables": text, "cases": rows, "truth": truths,
                                       "results": results}, indent=1, default=str))


def main(argv=None) -> int:
    a = parse_args(argv)
    if a.regrade:
        return regrade(Path(a.regrade), a.model)
    from tqdm import tqdm

    from exudyn_rotor import default_model_path
    from exudyn_rotor.blas import limit_blas_threads
    from exudyn_rotor.model.loader import load_model
    limit_blas_threads()
    model_path = a.model or str(default_model_path())
    model = load_model(model_path)
    if a.generate_only and not a.work:
        raise SystemExit("bench_loop_blind: --generate-only needs --work FOLDER (where to keep "
                         "the cases)")
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="blind-"))
    try:
        t0 = time.perf_counter()
        truths = generator.generate(model, a.n_cases, a.seed, work, a.classes, progress=True)
        print(f"generated {len(truths)} cases in {time.perf_counter() - t0:.1f} s under {work}")
        if a.generate_only:
            return 0
        # every finished case is appended at once to WORK/results.jsonl: a run that is
        # stopped keeps what it did, and --work with --resume continues it
        log = work / "results.jsonl"
        results = load_results(log) if a.resume else {}
        if not a.resume:
            log.unlink(missing_ok=True)
        todo = [i for i in range(len(truths)) if i not in results]
        # multiprocessing.Pool: its exit terminates the workers, so a Ctrl-C (or an error)
        # stops at once (a ProcessPoolExecutor's exit would first run every queued case)
        with multiprocessing.Pool(min(a.jobs, MAX_JOBS), _worker_init) as pool, \
                open(log, "a", encoding="utf-8") as fh:
            jobs = [(i, truths[i]["folder"], model_path) for i in todo]
            for i, res in tqdm(pool.imap_unordered(_run_indexed, jobs), total=len(jobs),
                               desc="close-loop"):
                results[i] = res
                fh.write(json.dumps({"case": i, "result": res}, default=str) + "\n")
                fh.flush()
        results = [results[i] for i in range(len(truths))]
        rows, text = grade_all(truths, results, model.end_bars.count, a.seed, model)
        print(text)
        if a.out:
            write_out(Path(a.out), rows, truths, text, results)
            print(f"wrote {a.out}")
        return 0
    finally:
        if not a.work:
            shutil.rmtree(work, ignore_errors=True)


def _worker_init():
    """Workers leave Ctrl-C to this process, which terminates them (no worker tracebacks)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_indexed(job):
    """(case index, run_case's result) for the worker pool."""
    i, folder, model_path = job
    return i, run_case(folder, model_path)


def grade_all(truths, results, bar_count: int, seed, model=None) -> tuple[list, str]:
    """Per-case rows and the tables. Broken-bar cases get the position's identifiability
    from the generator's physics (blind/identifiability.py; cached in the work dir)."""
    if model is None and any(grading.needs_position(t) for t in truths):
        from exudyn_rotor import default_model_path
        from exudyn_rotor.model.loader import load_model
        model = load_model(str(default_model_path()))
    rows = [grading.grade(t, r, bar_count, position=grading.position_record(model, t))
            for t, r in zip(truths, results)]
    for row, r in zip(rows, results):
        row["claims"] = json.dumps(grading.claimed_effects(r.get("report") or {}))
    return rows, report_text(rows, seed)


def load_results(log: Path) -> dict:
    """{case index: raw result} from a results.jsonl (missing file: empty)."""
    out = {}
    if log.is_file():
        for line in log.read_text(encoding="utf-8").splitlines():
            try:
                d = json.loads(line)
            except json.JSONDecodeError:
                continue            # a line cut by a kill
            out[int(d["case"])] = d["result"]
    return out


def regrade(path: Path, model_path: str | None = None) -> int:
    """Tables again, without the loop, from a stored --out JSON (its truth and raw results)
    or from a --work folder (truth/*.json + results.jsonl; the finished cases only)."""
    path = Path(path)
    if path.is_dir():
        truths = [json.loads(f.read_text()) for f in sorted((path / "truth").glob("case_*.json"))]
        res = load_results(path / "results.jsonl")
        pairs = [(t, res[i]) for i, t in enumerate(truths) if i in res]
        if not pairs:
            raise SystemExit(f"bench_loop_blind: {path} has no finished cases (results.jsonl)")
        truths, results = [p[0] for p in pairs], [p[1] for p in pairs]
    else:
        d = json.loads(path.read_text())
        if not d.get("results"):
            raise SystemExit(f"bench_loop_blind: {path} has no raw results (written by an older "
                             "version); rerun the benchmark")
        truths, results = d["truth"], d["results"]
    model = None
    if any(grading.needs_position(t) for t in truths):
        from exudyn_rotor import default_model_path
        from exudyn_rotor.model.loader import load_model
        model = load_model(model_path or str(default_model_path()))
    _, text = grade_all(truths, results, model.end_bars.count if model else 62,
                        truths[0]["seed"], model)
    print(text)
    return 0


def report_text(rows, seed) -> str:
    nf, nc = grading.false_claim_rate(rows)
    errs = [r for r in rows if r["error"]]
    lines = [f"## Blind close-loop benchmark (seed {seed}, {len(rows)} cases)", "",
             grading.table(rows, "class"), "", grading.table(rows, "kind"), "",
             "Library effects above the noise, by data condition:", "",
             grading.condition_table(rows), "", "Broken and cracked bars by size:", "",
             grading.bars_table(rows), "", "Out-of-library residuals, localisation:", "",
             grading.located_table(rows), "",
             (f"false claims of a library effect on noise-only, out-of-library and finer-Rayleigh "
              f"data: {nf} of {nc} ({100.0 * nf / max(nc, 1):.1f} %; target <= 2 %)")]
    if errs:
        lines.append(f"{len(errs)} case(s) ended in an error: "
                     + "; ".join(f"case {r['case']}: {r['error']}" for r in errs[:5]))
    return "\n".join(lines)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("bench_loop_blind: interrupted (Ctrl-C)", file=sys.stderr)
        sys.exit(130)
