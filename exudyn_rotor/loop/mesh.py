"""The model's own mesh error is not physics (issue 9, item 6).

Before diagnosing, the discretization of the shaft is checked over the measured band:
every shaft element is split in two (:func:`refine_model`: the node numbering is mapped,
shaft node k -> 2k - 1, rings after the new shaft nodes; bearings, disks, armature, rings
and bars follow), the refined model's modes are matched to the fitted modes (MAC on the
DOFs of the original nodes, then frequency), and the frequency changes are compared with
the noise. Where a change exceeds ``MESH_Z`` standard deviations, the report says so; where
in addition the residual follows the refinement (regression coefficient of the residual on
the mesh change near 1, with a small standard error: the measured physics is finer than the
mesh) the diagnosis runs on the refined model with the measured sensor nodes mapped onto it
(:func:`map_data`), so that the verdict is about physics, not mesh.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..model.schema import RotorModel
from .measured import MeasuredData

#: a mode whose frequency moves by more than this many standard deviations when every
#: shaft element is split is mesh-limited
MESH_Z = 1.0
#: the data "follow the refinement" when the residual regresses on the mesh change with a
#: coefficient within BETA_TOL of 1 and a standard error below SE_MAX
BETA_TOL = 0.5
SE_MAX = 0.2


def refine_model(model: RotorModel) -> tuple[RotorModel, dict]:
    """A copy of ``model`` with every shaft element split in two, and the node map
    (old 1-based node -> new 1-based node)."""
    m = model.copy()
    sh = m.shaft
    n_old = sh.n_nodes
    x = np.asarray(sh.node_x, float)
    xn = np.empty(2 * n_old - 1)
    xn[0::2] = x
    xn[1::2] = 0.5 * (x[:-1] + x[1:])
    sh.node_x = xn
    sh.outer_d = np.repeat(np.asarray(sh.outer_d, float), 2)
    sh.inner_d = np.repeat(np.asarray(sh.inner_d, float), 2)
    for obj in [sh] + list(sh.layers):         # per-element damping alpha M + beta K follows
        for k in ("alpha", "beta"):
            if getattr(obj, k) is not None:
                setattr(obj, k, np.repeat(np.asarray(getattr(obj, k), float), 2))
    for ly in sh.layers:                       # element e (1-based) -> 2e - 1 and 2e
        el = np.asarray(ly.elements, int)
        ly.elements = np.ravel(np.column_stack([2 * el - 1, 2 * el]))
        ly.outer_d = np.repeat(np.asarray(ly.outer_d, float), 2)
        ly.inner_d = np.repeat(np.asarray(ly.inner_d, float), 2)
    n_new = len(xn)
    nmap = {k: 2 * k - 1 for k in range(1, n_old + 1)}
    for j, k in enumerate(range(n_old + 1, model.n_nodes + 1)):
        nmap[k] = n_new + 1 + j
    for d in m.disks:
        d.node = nmap[d.node]
    for b in m.bearings:
        b.node = nmap[b.node]
    if m.armature is not None:
        m.armature.nodes = [nmap[k] for k in m.armature.nodes]
    for r in m.rings:
        r.node = nmap[r.node]
    if m.end_bars is not None:
        for s in m.end_bars.sides:
            s.packet_node = nmap[s.packet_node]
            s.ring_node = nmap[s.ring_node]
    return m, nmap


def map_data(data: MeasuredData, nmap: dict) -> MeasuredData:
    """The same measurement with its sensor nodes mapped onto the refined model."""
    from dataclasses import replace
    return replace(data, sensors=[(nmap[int(nd)], dof) for nd, dof in data.sensors])


def _dof_map(nmap: dict) -> np.ndarray:
    return np.concatenate([np.arange(6 * (nmap[k] - 1), 6 * nmap[k]) for k in sorted(nmap)])


def mesh_check(model: RotorModel, base_fit, target, speed_rpm: float) -> dict:
    """Frequency change of the fitted modes when every shaft element is split.

    ``base_fit``: the p-only fit (its model and modes); returns per mode the coarse and fine
    frequency, the change [Hz] and in standard deviations, and ``mesh_limited`` (any mode
    beyond ``MESH_Z``).
    """
    from .basefit import modal_of
    fine, nmap = refine_model(base_fit.model)
    mf = modal_of(fine, speed_rpm)
    dm = _dof_map(nmap)
    st = base_fit.state
    Xc = st.shapes[:, base_fit.indices]
    Ff = np.array([md.frequency_hz for md in mf.modes])
    el = np.nonzero(Ff > 1.0)[0]
    Xf = np.column_stack([np.asarray(mf.modes[k].shape)[dm] for k in el])
    num = np.abs(Xc.conj().T @ Xf) ** 2
    den = np.outer(np.sum(np.abs(Xc) ** 2, axis=0), np.sum(np.abs(Xf) ** 2, axis=0))
    mac = num / np.maximum(den, 1e-300)
    fc = base_fit.f_model
    cost = -mac + 0.5 * np.abs(np.log(Ff[el][None, :] / np.maximum(fc[:, None], 1e-9)))
    r, c = linear_sum_assignment(cost)
    f_fine = np.full(len(fc), np.nan)
    f_fine[r] = Ff[el[c]]
    dz = (f_fine - fc) / target.sigma
    per = [{"measured": target.labels[i], "f_coarse": float(fc[i]), "f_fine": float(f_fine[i]),
            "change_rel": float(f_fine[i] / fc[i] - 1.0), "change_z": float(dz[i])}
           for i in range(len(fc))]
    zc = (fc - target.f_meas) / target.sigma
    zf = (f_fine - target.f_meas) / target.sigma
    worst = int(np.nanargmax(np.abs(dz))) if len(dz) else 0
    limited = bool(len(dz) and np.nanmax(np.abs(dz)) > MESH_Z)
    # do the data follow the refinement? regression of the residual on the mesh change
    # (both in standard deviations): beta ~ 1 when the measured physics is the finer one,
    # ~ 0 when the data come from the coarse mesh; se from the scatter around the fit
    ok = ~np.isnan(dz)
    r = -zc[ok]
    dd = dz[ok]
    dd2 = float(dd @ dd)
    beta = float(r @ dd / dd2) if dd2 > 0 else 0.0
    resid = r - beta * dd
    se = float(np.sqrt(max(resid @ resid, 0.0) / max(len(dd) - 1, 1) / dd2)) if dd2 > 0 else np.inf
    prefer = bool(limited and abs(beta - 1.0) <= BETA_TOL and se <= SE_MAX)
    return {"mesh_limited": limited, "threshold_z": MESH_Z,
            "beta": beta, "beta_se": se, "data_follow_refinement": prefer,
            "chi2_as_given": float(np.nansum(zc ** 2)), "chi2_refined_same_p": float(np.nansum(zf ** 2)),
            "max_change_z": float(np.nanmax(np.abs(dz))) if len(dz) else 0.0,
            "worst_mode": per[worst] if per else None, "per_mode": per,
            "refined_elements": fine.shaft.n_elements, "node_map": {int(k): int(v) for k, v in nmap.items()}}


class Numbering:
    """The user's (paper's) node numbering of what the diagnosis reports.

    On the model as given (``nmap`` None) every node is reported as it is. On the refined
    model (``nmap``: user node -> refined node, :func:`refine_model`; ``x``: the refined
    shaft's node positions [m]) a refined node that is a user node is reported by its user
    number, a node the refinement added (between user nodes k and k + 1) as "between nodes
    k and k + 1" with its axial position, and a refined shaft element as the half of the
    user's element it is.
    """

    def __init__(self, nmap: dict | None = None, x=None):
        self.inv = {int(v): int(k) for k, v in (nmap or {}).items()}
        self.x = None if x is None else np.asarray(x, float)
        self.refined = nmap is not None

    @classmethod
    def of_refined(cls, fine: RotorModel, nmap: dict) -> "Numbering":
        return cls(nmap, fine.shaft.node_x)

    def user_node(self, k: int) -> int | None:
        """The user's node number of node ``k``, None for a node the refinement added."""
        k = int(k)
        return k if not self.refined else self.inv.get(k)

    def between(self, k: int) -> tuple[int, int]:
        """The user's nodes either side of an added node ``k`` (refined node 2j: j, j + 1)."""
        return int(k) // 2, int(k) // 2 + 1

    def nodes(self, ks) -> list[int]:
        """User node numbers of nodes ``ks`` (an added node stands for its two neighbours)."""
        out = []
        for k in ks:
            u = self.user_node(k)
            for v in ([u] if u is not None else self.between(k)):
                if v not in out:
                    out.append(v)
        return out

    def node_text(self, k: int) -> str:
        u = self.user_node(k)
        if u is not None:
            return f"node {u}"
        a, b = self.between(k)
        return f"between nodes {a} and {b} (x = {self.x[int(k) - 1]:.3f} m)"

    def element_text(self, e: int, n1: int, n2: int) -> str:
        """Shaft element ``e`` (1-based) between nodes ``n1`` and ``n2``."""
        if not self.refined:
            return f"shaft element {e} (nodes {n1}-{n2})"
        E = (int(e) + 1) // 2
        half = "first" if int(e) % 2 else "second"
        return (f"shaft element {E} (nodes {E}-{E + 1}), its {half} half (x = "
                f"{self.x[int(n1) - 1]:.3f}-{self.x[int(n2) - 1]:.3f} m)")

    def choice(self, ch: dict | None) -> dict | None:
        """An effect's choice with its ``node`` in the user's numbering (an added node:
        ``between_nodes`` and ``x_m`` instead)."""
        if not self.refined or not ch or "node" not in ch:
            return ch
        k = int(ch["node"])
        u = self.user_node(k)
        if u is not None:
            return {**ch, "node": u}
        rest = {a: v for a, v in ch.items() if a != "node"}
        return {**rest, "between_nodes": list(self.between(k)), "x_m": float(self.x[k - 1])}

    def text(self, s: str) -> str:
        """A message written in the refined numbering ("node 13") in the user's."""
        if not self.refined or not isinstance(s, str):
            return s
        import re
        return re.sub(r"\bnode (\d+)\b", lambda m: self.node_text(int(m.group(1))), s)
