"""``exudyn-rotor start MODEL --supply dol|vf|torque --duration S --out DIR``.

An electromechanical start of the rotor: the model's ``[motor]`` machine (Krause's
fifth-order model) on a direct-on-line, V/f-ramp or prescribed-torque supply, coupled
both ways to the rotor (NumPy reference or the Exudyn multibody model), the load of
``[motor.load]``, bar-end stresses and damage per start. Writes into DIR (atomically,
with manifest.json): start.npz (time, speed_rpm, slip, stator_currents_abc, airgap_torque,
shaft_torque per element, coupling_torque, q = node displacements in paper DOFs with the spin
removed, bar_force / bar_moment of every bar in its axes xi, eta, zeta at <= 4000 times
bar_time, the bar stress map), fatigue.json, damage.csv, summary.json and the figures
torque_speed.png, torque_vs_speed.png, coupling_torque.png, bar_stress.png,
damage_polar.png, spectrogram.png.
"""
from __future__ import annotations

import json

import numpy as np

from ..model.errors import InputError
from ..options import finite_float, float_range, int_range, nonneg_float, positive_float, show_progress

RPM = np.pi / 30.0


def register(sub) -> None:
    s = sub.add_parser("start", help="electromechanical motor start: machine + rotor + bar fatigue",
                       description=__doc__.split("\n\n")[1])
    s.add_argument("model", help="rotor model file (TOML) with a [motor] table")
    s.add_argument("--supply", required=True, choices=("dol", "vf", "torque"),
                   help="dol: direct-on-line at rated voltage and frequency; vf: inverter V/f ramp; "
                        "torque: prescribed Kloss torque-speed curve of the machine (no electrical states) (required)")
    s.add_argument("--duration", required=True, type=float_range(0.0, 60.0, lo_open=True, what="a duration [s]"),
                   help="simulated time [s], 0 < S <= 60 (required)")
    s.add_argument("--dt", type=float_range(1e-7, 1e-3, what="a time step [s]"), default=1e-4,
                   help="time step [s] (default 1e-4; 1e-7..1e-3)")
    s.add_argument("--switch-angle", type=finite_float("an angle [deg]"), default=0.0,
                   help="phase-a voltage angle at switch-on [deg] (default 0)")
    s.add_argument("--ramp-time", type=positive_float("a time [s]"), default=2.0,
                   help="V/f: frequency ramp time to the rated frequency [s] (default 2.0)")
    s.add_argument("--f-start", type=nonneg_float("a frequency [Hz]"), default=0.5,
                   help="V/f: start frequency [Hz] (default 0.5)")
    s.add_argument("--boost", type=float_range(0.0, 0.5, what="a fraction"), default=0.03,
                   help="V/f: voltage boost at zero frequency, fraction of rated voltage [-] (default 0.03)")
    s.add_argument("--interrupt", default=None, metavar="OFF:ON",
                   help="supply interruption from OFF to ON [s] and re-closure (default none)")
    s.add_argument("--engine", choices=("numpy", "exudyn-linear", "exudyn"), default="exudyn-linear",
                   help="exudyn-linear: the linear model in one sparse Exudyn object (fastest); numpy: NumPy "
                        "reference; exudyn: the full Exudyn multibody model (default exudyn-linear)")
    s.add_argument("--q0", action="append", metavar="NODE.DOF:VALUE[,...]",
                   help="initial displacement at rest, paper node and DOF (u v w [m], phi theta psi [rad]) as "
                        "in start.npz's dof_labels, e.g. 8.v:1e-5,8.w:5e-6 (|VALUE| <= "
                        f"{Q0_MAX_TRANSLATION:g} m or {Q0_MAX_ROTATION:g} rad; repeatable; engines numpy and "
                        "exudyn; default: undeformed)")
    s.add_argument("--no-load", action="store_true", help="ignore [motor.load] (free acceleration) (default: off)")
    s.add_argument("--save-every", type=int_range(1, 1000, "an integer"), default=1,
                   help="keep every k-th step in start.npz and for the fatigue count [-] (default 1)")
    s.add_argument("--out", required=True, help="output folder (required; written atomically with manifest.json)")
    s.set_defaults(func=cmd_start)


#: the largest initial displacement of --q0 [m] and rotation [rad]: a small deflection of
#: the linear rotor model (a tenth of the bundled rotor's ~1e-1 m radii; 1e-2 rad)
Q0_MAX_TRANSLATION = 1e-2
Q0_MAX_ROTATION = 1e-2
Q0_SPEC = "NODE.DOF:VALUE[,NODE.DOF:VALUE...] with DOF u v w [m] or phi theta psi [rad], e.g. 8.v:1e-5,8.w:5e-6"


def parse_q0(texts, model) -> np.ndarray | None:
    """``--q0`` entries (NODE.DOF:VALUE, comma-separated, repeatable) as the rotor's
    paper-coordinate initial displacement (None without entries). Refused: a bad form, a
    node outside 1..n_nodes, an unknown DOF, a DOF given twice, a non-finite value or one
    beyond Q0_MAX_TRANSLATION [m] / Q0_MAX_ROTATION [rad]."""
    import math

    from ..model.schema import DOF_NAMES, dof_index
    if not texts:
        return None
    q = np.zeros(model.n_dof)
    seen = set()
    key = "--q0"
    for item in (x for t in texts for x in t.split(",")):
        item = item.strip()
        label, sep, val = item.partition(":")
        nd_s, dot, dof = label.strip().partition(".")
        if not sep or not dot:
            raise InputError("<command line>", key, f"entry is {item!r}", Q0_SPEC)
        try:
            node = int(nd_s)
        except ValueError:
            raise InputError("<command line>", key, f"node is {nd_s!r}, not an integer", Q0_SPEC) from None
        if not 1 <= node <= model.n_nodes:
            raise InputError("<command line>", key, f"names node {node}, but the model has nodes 1..{model.n_nodes}",
                             f"a node number 1..{model.n_nodes}; {Q0_SPEC}")
        dof = dof.strip()
        if dof not in DOF_NAMES:
            raise InputError("<command line>", key, f"DOF is {dof!r}", f"one of {' '.join(DOF_NAMES)}; {Q0_SPEC}")
        try:
            v = float(val)
        except ValueError:
            raise InputError("<command line>", key, f"value of {node}.{dof} is {val!r}, not a number",
                             Q0_SPEC) from None
        rot = dof in ("phi", "theta", "psi")
        lim = Q0_MAX_ROTATION if rot else Q0_MAX_TRANSLATION
        if not math.isfinite(v) or abs(v) > lim:
            raise InputError("<command line>", key, f"value of {node}.{dof} is {val.strip()}",
                             f"a finite |value| <= {lim:g} {'rad' if rot else 'm'} (a small deflection)")
        i = dof_index(node, dof)
        if i in seen:
            raise InputError("<command line>", key, f"gives {node}.{dof} twice", "each NODE.DOF once")
        seen.add(i)
        q[i] = v
    return q


def _interruption(text):
    from .supply import Interruption
    if text is None:
        return None
    try:
        a, b = (float(x) for x in text.split(":"))
    except ValueError:
        raise InputError("<command line>", "--interrupt", f"is {text!r}", "OFF:ON times in s, e.g. 0.8:0.9") from None
    if not (np.isfinite(a) and np.isfinite(b) and 0 <= a < b):
        raise InputError("<command line>", "--interrupt", f"is {text!r}", "0 <= OFF < ON [s]")
    return Interruption(a, b)


def make_drive(machine, supply: str, a):
    from .engines import Drive
    from .supply import dol_for, kloss_for, vf_for
    intr = _interruption(getattr(a, "interrupt", None))
    if supply == "dol":
        sp = dol_for(machine, a.switch_angle, intr)
        label = f"direct-on-line {machine.rated_voltage:g} V, {machine.rated_frequency:g} Hz, switch angle {a.switch_angle:g} deg"
    elif supply == "vf":
        sp = vf_for(machine, a.ramp_time, a.f_start, a.boost, a.switch_angle, intr)
        label = f"V/f ramp {a.f_start:g} -> {machine.rated_frequency:g} Hz in {a.ramp_time:g} s, boost {a.boost:g}"
    else:
        if intr is not None:
            raise InputError("<command line>", "--interrupt", "is given with --supply torque",
                             "an interruption only with a voltage supply (dol or vf)")
        sp = kloss_for(machine)
        label = f"Kloss curve T_b = {sp.breakdown_torque:.0f} N m, s_b = {sp.breakdown_slip:.3f}"
    if intr is not None:
        label += f", interrupted {intr.off_time:g}-{intr.on_time:g} s"
    return Drive(machine, sp), label


def shaft_torques(model, q) -> np.ndarray:
    """(n_t, n_elements) torque in each shaft element [N m] = G J_p / L (phi_{e+1} - phi_e)."""
    from ..assembly.shaft_element import torsional_stiffness
    sh = model.shaft
    phi = q[:, 3:6 * sh.n_nodes:6]
    return (phi[:, 1:] - phi[:, :-1]) * torsional_stiffness(sh)[None, :]


def run(model, drive, label, duration, dt, engine="numpy", load=..., save_every=1, progress=True, q0=None):
    """Run the start and its fatigue assessment; returns (arrays dict for start.npz, fatigue result).
    ``q0``: the rotor's initial displacement (paper coordinates; engines numpy and exudyn)."""
    from ..fatigue.assess import assess, torsion_frequencies
    from ..fatigue.stress import stress_map
    from .engines import StartSpec, load_from_model, run_start, structure_from_model
    ld = load_from_model(model) if load is ... else load
    smap = stress_map(model)                 # refuse a cage without a section early
    kw = {} if q0 is None else {"q0": q0}
    r = run_start(model, drive, StartSpec(duration, dt, save_every), engine=engine, progress=progress, load=ld,
                  **kw)
    if not np.all(np.isfinite(r.speed)) or np.max(np.abs(r.speed)) > 10 * drive.machine.sync_speed:
        raise RuntimeError("the start diverged (speed non-finite or > 10 x synchronous); try a smaller --dt")
    st = structure_from_model(model, load=ld)
    f_t = torsion_frequencies(st)
    m = drive.machine
    n = model.n_dof
    i = m.currents(r.lam)
    th = 2 * np.pi / 3
    ia = i[:, 0]
    ib = -0.5 * i[:, 0] - np.sqrt(3) / 2 * i[:, 1]
    ic = -0.5 * i[:, 0] + np.sqrt(3) / 2 * i[:, 1]
    _ = th
    fq = np.array([drive.supply.frequency(t) for t in r.t])
    ws = 2 * np.pi * np.maximum(fq, 1e-9) / m.pole_pairs
    d = {"time": r.t, "speed_rpm": r.speed / RPM, "slip": (ws - r.speed) / ws if drive.electrical else
             (m.sync_speed - r.speed) / m.sync_speed,
             "supply_frequency": fq, "flux_linkages": r.lam, "stator_currents_abc": np.column_stack([ia, ib, ic]),
             "currents_qd": i, "airgap_torque": r.torque, "spin_angle": r.angle, "q": r.q[:, :n],
             "dof_labels": np.array(model_labels(model)), "shaft_torque": shaft_torques(model, r.q[:, :n]),
             "coupling_torque": r.coupling_torque, "load_speed_rpm": r.load_speed / RPM,
             "load_node": ld.node if ld is not None else 0, "rated_torque": m.rated_torque,
             "sync_rpm": m.sync_speed / RPM, "torsion_hz": f_t, "engine": r.engine, "dt": r.dt,
             "steps_per_second": r.steps_per_second, "supply_label": label,
             "sn_bar": np.array([model.fatigue.bar.amplitude_ref, model.fatigue.bar.cycles_ref,
                              model.fatigue.bar.slope, model.fatigue.bar.ultimate]),
             "sn_joint": np.array([model.fatigue.joint.amplitude_ref, model.fatigue.joint.cycles_ref,
                                model.fatigue.joint.slope, model.fatigue.joint.ultimate]),
             "mean_stress": model.fatigue.mean_stress}
    d.update(smap.as_dict())
    from ..fatigue.stress import all_bar_loads, rotate_to_rotor
    k = max(1, int(np.ceil(len(r.t) / 4000)))        # at most ~4000 samples of every bar's loads
    Lb = all_bar_loads(smap, rotate_to_rotor(r.q[::k, :n], r.angle[::k]))
    d.update(bar_time=r.t[::k], bar_force=Lb[..., :3].astype(np.float32),
             bar_moment=Lb[..., 3:].astype(np.float32), bar_names=np.array(smap.names))
    fr = assess(smap, r.t, r.q[:, :n], r.angle, r.speed, model.fatigue, f_t, progress=progress)
    # infinite damage (a stress at or above the ultimate) = failure in the first start: stored as
    # 1 per start with the flag, so that start.npz holds finite numbers only
    d["bar_damage"] = np.where(np.isinf(fr.damage), 1.0, fr.damage)
    d["bar_immediate_failure"] = np.isinf(fr.damage)
    d["bar_max_stress"] = fr.max_stress
    return d, fr, smap


def model_labels(model):
    from ..model.schema import dof_labels
    return dof_labels(model.n_nodes)


def write_outputs(folder, d, fr, smap, machine, plots=True):
    from pathlib import Path
    folder = Path(folder)
    np.savez_compressed(folder / "start.npz", **d)
    write_fatigue(folder, fr, smap, d, plots=plots)
    if plots:
        from ..plotting import start as P
        P.torque_speed_time(d, folder / "torque_speed.png")
        P.torque_vs_speed(d, machine, folder / "torque_vs_speed.png")
        if d["load_node"]:
            P.coupling_torque(d, folder / "coupling_torque.png")
            P.spectrogram(d["time"], d["coupling_torque"], d["torsion_hz"], folder / "spectrogram.png")
        else:
            P.spectrogram(d["time"], d["shaft_torque"][:, 0], d["torsion_hz"], folder / "spectrogram.png")


def write_fatigue(folder, fr, smap, d, plots=True):
    """fatigue.json, damage.csv, bar_stress.png, damage_polar.png for a FatigueResult."""
    from pathlib import Path

    from ..fatigue.stress import bar_loads, point_histories, rotate_to_rotor
    folder = Path(folder)
    (folder / "fatigue.json").write_text(dumps_finite(fr.summary()))
    stf = fr.starts_to_failure
    rows = [("bar,damage_packet_face,damage_ring_joint,starts_to_failure_packet,starts_to_failure_joint,"
            "max_stress_packet_Pa,max_stress_joint_Pa")]
    for k, nm in enumerate(fr.names):
        rows.append(",".join([nm] + [_csv_number(x) for x in (fr.damage[k, 0], fr.damage[k, 1], stf[k, 0], stf[k, 1],
                                                               fr.max_stress[k, 0], fr.max_stress[k, 1])]))
    (folder / "damage.csv").write_text("\n".join(rows) + "\n")
    if not plots:
        return
    from ..plotting import start as P
    order = np.argsort(fr.damage.ravel())[::-1][:3]
    qr = rotate_to_rotor(d["q"], d["spin_angle"])
    hist = []
    for o in order:
        j, e = divmod(int(o), 2)
        sig = point_histories(smap, bar_loads(smap, qr, j), j, e, d["speed_rpm"] * RPM)[0][:, fr.worst_corner[j, e]]
        hist.append((f"bar {fr.names[j]}, {('packet face', 'ring joint')[e]}: D = {fr.damage[j, e]:.2e}/start", sig))
    P.worst_bar_stresses(d["time"], hist, folder / "bar_stress.png")
    w = fr.worst
    # damage >= 1 per start (up to infinite: stress at or above the ultimate) fails in the first start
    shown = np.minimum(fr.damage, 1.0)
    P.damage_polar(fr.names, smap.beta, shown, folder / "damage_polar.png",
                   title=f"worst: bar {w['bar']} at the {w['end']} end, {min(w['damage_per_start'], 1.0):.2e}"
                         f"{' (>= 1 drawn as 1)' if w['damage_per_start'] >= 1 else ''} per start "
                         f"({starts_text(w['starts_to_failure'])}), mostly '{w['mode']}'")


def start_state(t, speed_rpm, sync_rpm) -> tuple[str, str]:
    """('steady' | 'accelerating' | 'decelerating' | 'stalled', sentence) from the last 10 % of the run."""
    t = np.asarray(t); w = np.asarray(speed_rpm)
    tail = t >= t[0] + 0.9 * (t[-1] - t[0])
    span = float(np.max(w[tail]) - np.min(w[tail]))
    end = float(w[-1])
    if abs(end) < 0.02 * sync_rpm:
        return "stalled", f"the rotor did not start (speed {end:.1f} rpm at the end)"
    trend = np.polyfit(t[tail], w[tail], 1)[0]
    # steady: small ripple at the end and the trend would not move the speed by 0.5 % of
    # synchronous over another run of the same length
    if span < 0.005 * abs(sync_rpm) and abs(trend) * (t[-1] - t[0]) < 0.005 * abs(sync_rpm):
        return "steady", f"running steadily at {end:.1f} rpm (slip {(sync_rpm - end) / sync_rpm:.4f})"
    kind = "accelerating" if trend > 0 else "decelerating"
    return kind, (f"still {kind} at the end ({end:.1f} rpm, {trend:+.0f} rpm/s): the start is not complete, "
                  "the damage per start covers only the simulated part; give a longer --duration")


#: samples a start must keep (start.npz, rainflow count, spectrogram)
MIN_SAMPLES = 16


def check_sampling(duration: float, dt: float, save_every: int) -> None:
    """Refuse a --duration/--dt/--save-every that keeps too few samples to assess."""
    steps = int(round(duration / dt))
    kept = steps // save_every + 1
    if steps < 1:
        raise InputError("<command line>", "--duration", f"is {duration:g} s, shorter than one --dt step ({dt:g} s)",
                         "a duration of several time steps")
    if kept < MIN_SAMPLES:
        raise InputError("<command line>", "--save-every", f"keeps {kept} of {steps} steps ({duration:g} s / {dt:g} s "
                         f"every {save_every})", f"at least {MIN_SAMPLES} kept samples: a smaller --save-every or "
                         "--dt, or a longer --duration")


#: the kept history (q and v of every DOF per kept step) at most [bytes]
MAX_HISTORY_BYTES = 4e9


def check_history_size(duration: float, dt: float, save_every: int, n_dof: int) -> None:
    """Refuse a run whose kept history would not fit in memory (before it starts)."""
    kept = int(round(duration / dt)) // save_every + 2
    size = kept * (2 * n_dof + 8) * 8.0
    if size > MAX_HISTORY_BYTES:
        raise InputError("<command line>", "--save-every", f"is {save_every}: {kept} kept steps x {n_dof} DOF need "
                         f"{size / 1e9:.1f} GB", f"at most {MAX_HISTORY_BYTES / 1e9:.0f} GB: a larger --save-every, "
                         "a larger --dt or a shorter --duration")


def json_safe(obj, notes: list, path: str = ""):
    """A copy of ``obj`` whose infinite floats are ``None`` (JSON null), each named in ``notes``
    (infinite starts to failure: no damage; infinite damage: failure in the first start)."""
    if isinstance(obj, dict):
        return {k: json_safe(v, notes, f"{path}.{k}" if path else str(k)) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v, notes, f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, (float, np.floating)) and not np.isfinite(obj):
        notes.append(f"{path} = null: {_INFINITE_MEANS.get(path.rsplit('.', 1)[-1], 'not finite')}")
        return None
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


_INFINITE_MEANS = {"starts_to_failure": "unlimited (no damage)",
                   "damage_per_start": "failure in the first start (stress at or above the ultimate)",
                   "max_damage_packet_face": "failure in the first start (stress at or above the ultimate)",
                   "max_damage_ring_joint": "failure in the first start (stress at or above the ultimate)"}


def dumps_finite(obj) -> str:
    """JSON text of ``obj`` without non-finite numbers (see :func:`json_safe`)."""
    notes: list = []
    safe = json_safe(obj, notes)
    if notes and isinstance(safe, dict):
        safe["null_values"] = notes
    return json.dumps(safe, indent=1, allow_nan=False, default=float)


def damage_text(x: float) -> str:
    """'damage 1.234e-05 per start', or the meaning of an infinite damage."""
    if not np.isfinite(x):
        return "damage infinite per start (stress at or above the ultimate: failure in the first start)"
    return f"damage {x:.3e} per start"


def starts_text(n: float) -> str:
    """'1.234e+05 starts to failure', or the meaning of an infinite / zero count."""
    if not np.isfinite(n):
        return "unlimited starts to failure (no damage)"
    if n == 0:
        return "failure in the first start (stress at or above the ultimate)"
    return f"{n:.3e} starts to failure"


def _csv_number(x: float) -> str:
    """damage.csv cells: empty for an infinite value (see the header of fatigue.json's notes)."""
    return f"{x:.6e}" if np.isfinite(x) else ""


def cmd_start(a) -> int:
    from ..model.loader import load_model
    from ..results.output import output_dir
    from .engines import machine_from_model
    check_sampling(a.duration, a.dt, a.save_every)
    model = load_model(a.model)
    check_history_size(a.duration, a.dt, a.save_every, model.n_dof)
    q0 = parse_q0(a.q0, model)
    if q0 is not None and a.engine == "exudyn-linear":
        raise InputError("<command line>", "--q0", "is given with --engine exudyn-linear (it starts undeformed)",
                         "--engine numpy or exudyn for an initial displacement")
    machine = machine_from_model(model)
    drive, label = make_drive(machine, a.supply, a)
    try:
        d, fr, smap = run(model, drive, label, a.duration, a.dt, a.engine, None if a.no_load else ...,
                          a.save_every, progress=show_progress(), q0=q0)
    except RuntimeError as e:
        raise InputError(a.model, "start", str(e), "a smaller --dt or a shorter --duration") from None
    w = fr.worst
    state, sentence = start_state(d["time"], d["speed_rpm"], float(d["sync_rpm"]))
    summary = {"supply": label, "engine": a.engine, "duration_s": a.duration, "dt_s": a.dt,
               "state_at_end": state, "state_note": sentence,
               "initial_displacement": {} if q0 is None else
               {lab: float(x) for lab, x in zip(model_labels(model), q0) if x != 0.0},
               "final_speed_rpm": float(d["speed_rpm"][-1]), "sync_rpm": float(d["sync_rpm"]),
               "peak_airgap_torque_Nm": float(np.max(np.abs(d["airgap_torque"]))),
               "rated_torque_Nm": float(d["rated_torque"]),
               "peak_coupling_torque_Nm": float(np.max(np.abs(d["coupling_torque"]))),
               "peak_stator_current_A": float(np.max(np.abs(d["stator_currents_abc"]))),
               "torsion_hz": [float(x) for x in d["torsion_hz"]], "worst_bar_end": w,
               "steps_per_second": float(d["steps_per_second"])}
    with output_dir(a.out, model_path=a.model) as tmp:
        write_outputs(tmp, d, fr, smap, machine)
        (tmp / "summary.json").write_text(dumps_finite(summary))
    print(f"{label}: {d['speed_rpm'][-1]:.1f} rpm after {a.duration:g} s (synchronous {d['sync_rpm']:.0f}); "
          f"peak air-gap torque {summary['peak_airgap_torque_Nm']:.0f} N m = "
          f"{summary['peak_airgap_torque_Nm'] / max(d['rated_torque'], 1e-9):.2f} x rated")
    print(f"state at the end: {sentence}")
    print(f"worst bar end: {w['bar']} ({w['end']}), {damage_text(w['damage_per_start'])}, "
          f"{starts_text(w['starts_to_failure'])}, mostly from '{w['mode']}'")
    print(f"wrote {a.out}")
    return 0
