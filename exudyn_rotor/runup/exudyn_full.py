"""``"exudyn-full"``: the multibody model of :func:`exudyn_rotor.build_exudyn` in a run-up.

Rigid bodies, armature couplings, bearing connectors and the end bars, either one
connector per bar (``bars="per-bar"``, for nonlinear bar laws) or one exactly equivalent
6x6 connector per ring (``bars="ring"``, the default: for linear bars between two rigid
bodies the summed stiffness about a reference point is the same force law; per-bar loads
are recovered from the relative motion afterwards, see
:meth:`~exudyn_rotor.runup.result.RunupResult.bar_loads`). The spin is the nodes' true
rotation.

Damping beyond the bearings is the build's linear extras object (external D_ext,
internal D_int and Omega K_circ, updated with the shaft's Omega G by
``ExudynRotor.set_spin_speed``). Loads (unbalance forces on the nodes' X, Y; drive,
ripple and load torques on their spin coordinates c) are the force vector of the Omega'
object (:class:`OmegaDotObject`, one ObjectGenericODE2 over all nodes), set once per step
in the PreStep function (a ramp: rows of one precomputed schedule). Differences to the
linear equations are the true large rotation (bars and bodies turn, torque x tilt
coupling), ~1e-3 relative on a fast ramp.

Ring vs per-bar (measured, tests/test_runup.py): equal to 1e-8 at constant speed; with
torque through the bars the torsion to 1.7e-9 .. 2.9e-9 (``rel_tol``, ``abs_tol`` 1e-6 ..
1e-8); the lateral motion during an acceleration
(the bars' twist under the transmitted torque I_ring Omega' times the tilts) by 3.5e-7
at 45000 rpm/s, dt 1e-4 (9.6e-8 at 5e-5: the h^2 lag of the per-bar correction below;
1.4e-6 .. 1.5e-6 at either dt without it).

The Omega' term (``RunupSpec.omega_dot_term``). Drive, ripple and load torques act on
the spin coordinate c of each node (a generalized force on the third Rxyz angle only, as
the linear shaft's own torsion couples the nodes). An exact rigid body
whose spin is driven that way has, linearised, the acceleration term of a prescribed third
angle, K[a, b] = G[a, b] times its spin acceleration c'' (Exudyn's Rxyz: a = theta first;
paper K[theta, psi] = G[theta, psi]); the linear FE shaft has none. One extra
ObjectGenericODE2 over all nodes (no mass, :class:`OmegaDotObject`) carries
Omega' K_acc - sum_b c_b'' K_b: the linear engines' term (none for
``omega_dot_term=False``, the exact physics of a torque about each body's own axis:
tests/rigid_disk_reference.py; K_acc for True; ROSS's Ksdt for "ross") and minus each
body's own term for the part of its spin torque that acts on c only (its true spin
acceleration less its connectors' axial moments), so that torque reaching a body through
the shaft acts about the body's axis, as a shaft's torsional moment does.

The connectors that carry a torque between two bodies about the axis (armature
couplings, ring connectors) get the same treatment: Exudyn's RigidBodySpringDamper turns its moment with marker 0's frame, so the
body of marker 1 received tau about its neighbour's axis (tau x relative tilt, a term that
depended on which body is marker 0); one more scalar per connector (its torque, from the
state like s_b) times :func:`axis_torque_correction` makes it act about each body's own
axis. Measured (tests/test_runup_omega_dot.py): Friswell 5.9.1 with
``drive_distribution="inertia"`` equals ROSS with and without Ksdt to 7e-7; the bundled
cage rotor equals the NumPy engine with and without the term to 5e-6 (inertia drive) and,
with the drive on the armature (torque through shaft, couplings and bars), to 1.1e-5 ..
7e-5 at dt 5e-5 and 5.8e-6 .. 2.7e-5 at 2.5e-5 (the per-step lag of s_b and the
connector torques under the start's torsional vibration; before the connector correction
1.0e-4 .. 2.4e-4 at every dt, 1.6e-4 .. 3.8e-4 with the couplings' markers swapped).
Per-bar connectors (``bars="per-bar"``) turn each bar's tangential force and axial
moment with the packet's frame in the same way, and each bar's axial force pair acts at
two markers that the twist puts apart (a couple on the packet body):
:func:`bar_axis_torque_correction` (one scalar per cage side, the side's summed torque)
removes both (Exudyn's generalized forces, twist x tilt part, bundled rotor: per-bar vs
ring on the packets' and rings' tilt rows up to 768 N m apart before, 0.62 N m with the
corrections, tests/test_runup_omega_dot.py; a DOL start from a lateral deflection with
30x ring inertia, per-bar vs ring 1.4e-5 -> 2.9e-9, tests/test_start_coupled.py).

With the default drive on one node the torsional vibration makes the rigid bodies'
gyroscopics follow their true spin Omega + phi', a torsion-lateral coupling the linear engines lack: 3.6e-3 on Friswell (x0.23 with a 10x
stiffer torsion, x0.024 with 100x: proportional to phi'), and a linear reference with
Omega + phi' in the disks' G equals this engine to 8e-5 (the lag of the extrapolated c'').

Cost: the PreStep of a ramp is three Exudyn calls (shaft Omega G rescaled, the Omega'
object's stiffness and force vector) and two state reads (~15 us of ~70 us per step on
the bundled rotor); measured against the former per-load calls and state copies in one
process: 1.16-1.18x the steps per second, same results to round-off.
"""
from __future__ import annotations

import time

import numpy as np

from ..assembly.acceleration import acceleration_stiffness
from ..exudyn_build.build import build_exudyn, finalize_mapping
from ..exudyn_build.mapping import block_permutation
from ..model.schema import dof_index
from ..units import RPM
from .checks import DivergenceMonitor
from .exudyn_linear import SparsePattern, matrix_container, triplets
from .chunked import chunk_ranges, runup_settings, solve_in_chunks
from .problem import LinearRunup
from .progress import Progress
from .result import RunupResult

BAR_FORMS = ("ring", "per-bar")
CHECK_EVERY = 32     # divergence check every k-th saved sample (and the whole history at the end)


def intrinsic_acceleration_stiffness(G_rigid: np.ndarray) -> np.ndarray:
    """The Omega' stiffness an exact rigid body of the full model has by itself (paper
    order): its spin driven through the third Rxyz angle c only, Lagrange's term of that
    prescribed angle sits in the first angle's rows (a = theta) and the second's columns
    (b = psi) and equals G there."""
    G = np.asarray(G_rigid, float)
    K = np.zeros_like(G)
    th, psi = np.arange(4, G.shape[0], 6), np.arange(5, G.shape[0], 6)
    K[np.ix_(th, psi)] = G[np.ix_(th, psi)]
    return K


def axis_torque_correction(node_a: int, node_b: int, n_dof: int) -> np.ndarray:
    """Paper-order stiffness per unit axial torque tau_B [N m] on body b of a connector
    from marker 0 on ``node_a`` to marker 1 on ``node_b``. Exudyn's RigidBodySpringDamper
    (useIntrinsicFormulation=False) turns its moment with marker 0's frame, so body b gets
    tau_B about body a's axis: beyond a torque about its own axis, the generalized forces
    Q_theta_b = tau_B (psi_a - psi_b), Q_psi_b = tau_B (theta_b - theta_a) (Rxyz a = theta,
    b = psi, first order). Adding tau_B times this matrix to the stiffness removes them:
    the torque acts about each body's own axis whichever body is marker 0, as a shaft's
    torsional moment and the linear equations have it."""
    K = np.zeros((n_dof, n_dof))
    tha, psa = 6 * (node_a - 1) + 4, 6 * (node_a - 1) + 5
    thb, psb = 6 * (node_b - 1) + 4, 6 * (node_b - 1) + 5
    K[thb, psa] += 1.0
    K[thb, psb] -= 1.0
    K[psb, thb] += 1.0
    K[psb, tha] -= 1.0
    return K


def bar_axis_torque_correction(model, side: str, n_dof: int) -> np.ndarray:
    """Paper-order stiffness per unit axial torque tau_B [N m] on the ring body of the
    per-bar connectors of one cage ``side`` (``bars="per-bar"``: marker 0 on the packet
    body a, marker 1 on the ring body b): the per-bar form of :func:`axis_torque_correction`.
    A bar carries its share of the torsion as its axial moment M_i (k_xixi) and as its
    tangential force F_i (k_zeta) at the coupling point P_i (radius r_i, angle beta_i);
    Exudyn turns both with marker 0's frame, so beyond its own-axis loads body b gets,
    with dtheta = (theta_a - theta_b, psi_a - psi_b) (first order):

    * from M_i: the moment M_i dtheta x e_x, as a connector on the axis;
    * from F_i: the force F_i dtheta x zeta_i = F_i (eta_i . dtheta) e_x at P_i, a moment
      -F_i r_i zeta_i (eta_i . dtheta) about b's node (for equal bars half the moment of
      the axial-moment form: the mean of zeta (eta . dtheta) over the ring is e_x x dtheta / 2).

    Under a twist the shares are k_zeta,i r_i^2 and k_xixi,i of the side's torsional
    stiffness sum k_tor = sum (k_zeta r^2 + k_xixi) (the phi-phi entry of the summed ring
    stiffness); broken or damaged bars (scaled k) carry their own shares.

    One more twist x tilt term, on the packet body a: a bar's axial force F_i = -k_xi,i
    delta_i (delta_i its axial stretch u_b - u_a - r_i zeta_i . (tilt_b - tilt_a)) acts on
    both bodies along marker 0's axis, at the two markers, which the twist dphi puts
    dphi r_i zeta_i apart: a couple (P_b - P_a) x F that no bar has (its end forces are
    collinear) and the ring form (both markers on the axis) lacks; with dphi = -tau_B /
    k_tor it is removed from body a's tilt rows.

    Adding tau_B times this matrix to the stiffness makes the bars' torque act about
    body b's own axis, as the ring form's summed connector has it with
    :func:`axis_torque_correction`, and removes the couple."""
    from ..assembly.end_bars import bars as end_bars
    sel = [b for b in end_bars(model) if b.side == side]
    K = np.zeros((n_dof, n_dof))
    if not sel:
        return K
    a_nd, b_nd = sel[0].packet_node, sel[0].ring_node
    tha, psa = 6 * (a_nd - 1) + 4, 6 * (a_nd - 1) + 5
    ua, ub, thb, psb = 6 * (a_nd - 1), 6 * (b_nd - 1), 6 * (b_nd - 1) + 4, 6 * (b_nd - 1) + 5
    k_tor = 0.0
    for b in sel:
        r = float(np.hypot(b.point[1], b.point[2]))
        eta = np.array([np.cos(b.beta), np.sin(b.beta)])      # (y, z) of the radial axis
        zeta = np.array([-eta[1], eta[0]])                     # tangential
        kf, km = b.k[2] * r * r, b.k[3]
        k_tor += kf + km
        # eta . dtheta as a row over [theta_a, psi_a, theta_b, psi_b]
        row = np.r_[eta, -eta]
        cols = [tha, psa, thb, psb]
        # force on u_b per unit F_i r_i: (eta . dtheta) / r; moment -zeta (eta . dtheta)
        K[ub, cols] += kf / r * row
        K[thb, cols] -= kf * zeta[0] * row
        K[psb, cols] -= kf * zeta[1] * row
        K += km * axis_torque_correction(a_nd, b_nd, n_dof)
        # the axial force's couple on the packet (see the docstring): per unit dphi (tau_B =
        # -k_tor dphi) r k_xi delta eta, delta = the bar's axial stretch (paper rows)
        delta = np.zeros(n_dof)
        delta[ua], delta[ub] = -1.0, 1.0
        delta[[tha, psa]] += r * zeta
        delta[[thb, psb]] -= r * zeta
        K[tha] += b.k[0] * r * eta[0] * delta
        K[psa] += b.k[0] * r * eta[1] * delta
    return K / k_tor if k_tor > 0.0 else K


def bar_axis_connectors(ex) -> list:
    """The per-bar form's end bars as torque-carrying connectors of
    :class:`OmegaDotObject`: per cage side (packet node, ring node, the summed 6x6
    stiffness of :func:`~exudyn_rotor.exudyn_build.items.ring_stiffness` for the side's
    axial torque, zero damping, :func:`bar_axis_torque_correction`); none for the ring
    form, whose summed connectors are in ``ex.axis_connectors``."""
    from ..exudyn_build.items import ring_stiffness
    model = ex.model
    if ex.bar_form != "per-bar" or not ex.bar_connectors or model.end_bars is None:
        return []
    out = []
    for s in model.end_bars.sides:
        K6, packet, ring, _ = ring_stiffness(model, s.side)
        out.append((packet, ring, K6, np.zeros((6, 6)),
                    bar_axis_torque_correction(model, s.side, model.n_dof)))
    return out


#: parts that are Exudyn connectors in the full model (their moments are physical torques)
CONNECTOR_PARTS = ("bearings", "armature_coupling", "bars")


class OmegaDotObject:
    """The full model's per-step inputs on ONE ObjectGenericODE2 over all nodes (no mass):
    its forceVector holds the run-up's loads (unbalance forces on the nodes' X, Y, drive,
    ripple and load torques on their spin coordinates c: generalized forces on the node
    coordinates, as LoadForceVector / LoadCoordinate would apply them, set with one call
    per step), its stiffness the Omega' term ``Omega' K_acc - sum_b s_b K_b`` (Exudyn
    coordinates). K_acc is the linear engines' term (zero with ``term`` False); K_b =
    intrinsic_acceleration_stiffness of rigid-body node b, the term that body has by itself
    for the part of its spin torque that acts on the coordinate c only (the drive loads,
    the linear shaft's torsion): s_b = c_b'' - tau_b / Ip_b, where c_b'' = Omega' + phi_b''
    is its true spin acceleration and tau_b the axial moment of its connectors (physical
    torques, bars and couplings: no such term), linearised from the connectors' parts of
    the assembly. Removing it makes every torque reaching a body act about the body's own
    axis, as a shaft's torsional moment does. Likewise + sum_c tau_c K_c for each connector
    of ``ex.axis_connectors`` (tau_c its torque on marker 1's body, K_c =
    :func:`axis_torque_correction`) and, in the per-bar form, for each cage side's bars
    (:func:`bar_axis_connectors`, K_c = :func:`bar_axis_torque_correction`). s_b and tau_c at the end of a step are extrapolated
    from the last two steps (2 s_n - s_(n-1), an O(h^2) lag).

    Per step (:meth:`update`): two state reads (three with connector damping), a few
    small products and one rescaled triplet set; without rigid bodies and without the
    term the stiffness is never touched."""

    def __init__(self, ex, term: bool, sign: str = "lagrange"):
        import exudyn as exu
        import exudyn.itemInterface as ii
        system, n_nodes = ex.system, ex.model.n_nodes
        self.Pa = Pa = block_permutation(n_nodes)
        G_rigid = system.G - system.parts["shaft"].G
        K_X = acceleration_stiffness(system.G, sign) if term else np.zeros_like(system.G)
        mats = [Pa @ K_X @ Pa.T]
        self.nodes = []
        ip = []
        for nd in range(1, n_nodes + 1):
            blk = np.zeros_like(G_rigid)
            sl = slice(6 * (nd - 1), 6 * nd)
            blk[sl, sl] = G_rigid[sl, sl]
            Kb = intrinsic_acceleration_stiffness(blk)
            if np.any(Kb):
                self.nodes.append(nd)
                ip.append(G_rigid[6 * (nd - 1) + 4, 6 * (nd - 1) + 5])
                mats.append(Pa @ Kb @ Pa.T)
        self.n_body = len(self.nodes)
        self.term = bool(np.any(mats[0]))
        phi = [6 * (nd - 1) + 3 for nd in self.nodes]
        parts = [system.parts[k] for k in CONNECTOR_PARTS if k in system.parts]
        K_rows = sum((np.asarray(p_.K)[phi] for p_ in parts), np.zeros((len(phi), system.n_dof)))
        C_rows = sum((np.asarray(p_.C)[phi] for p_ in parts), np.zeros((len(phi), system.n_dof)))
        # the connectors' torques about the axis, made to act about each body's own axis:
        # one more scalar each (-tau_B, extrapolated like s_b) times axis_torque_correction
        kc, cc = [], []
        conns = [(a_, b_, K6, C6, None) for a_, b_, K6, C6 in ex.axis_connectors] + bar_axis_connectors(ex)
        for a_nd, b_nd, K6, C6, Kc in (conns if self.nodes else []):
            if Kc is None:
                Kc = axis_torque_correction(a_nd, b_nd, system.n_dof)
            mats.append(Pa @ Kc @ Pa.T)
            for rows, A6 in ((kc, K6), (cc, C6)):
                r_ = np.zeros(system.n_dof)       # -tau_B = A6[phi] (x_B - x_A)
                r_[6 * (b_nd - 1):6 * b_nd] += A6[3]
                r_[6 * (a_nd - 1):6 * a_nd] -= A6[3]
                rows.append(r_)
            ip.append(1.0)
        self.ip = np.array(ip, float)
        self.K_rows = np.vstack([K_rows] + kc)
        self.C_rows = np.vstack([C_rows] + cc)
        nz = np.zeros(mats[0].shape, bool)
        for A in mats:
            nz |= A != 0.0
        r, c = np.nonzero(nz)
        if len(r) == 0:
            r, c = np.array([0]), np.array([0])
        self.n = n = mats[0].shape[0]
        self.D = np.column_stack([A[r, c] for A in mats])
        self.trip = np.column_stack([r, c, np.zeros(len(r))]).astype(float)
        self.vals = np.zeros(len(r))
        self.x = np.zeros(len(mats))
        self.mc = exu.MatrixContainer()
        self.mc.SetWithSparseMatrixCSR(n, n, self.trip, useDenseMatrix=False)
        empty = exu.MatrixContainer()
        empty.Initialize(n, n, useDenseMatrix=False)
        self.force = np.zeros(n)
        self.obj = ex.mbs.AddObject(ii.ObjectGenericODE2(
            name="omega_dot", nodeNumbers=[ex.nodes[i] for i in range(1, n_nodes + 1)],
            massMatrix=empty, dampingMatrix=empty, stiffnessMatrix=self.mc, forceVector=list(self.force),
            visualization=ii.VObjectGenericODE2(show=False)))
        self.c_idx = None
        self._prev = [None]     # s_b of the last step

    def local(self, paper_dofs) -> np.ndarray:
        """The object's coordinate index of each paper DOF index (its force vector order)."""
        return np.argmax(self.Pa[:, np.asarray(paper_dofs, int)], axis=0)

    def finalize(self, ex) -> None:
        """After Assemble: the ODE2 index of each body's spin coordinate c and the
        connector rows in Exudyn coordinates (s_b = c_b'' + Wq q + Wv v)."""
        self.c_idx = np.array([ex.ode2_index[nd] + 5 for nd in self.nodes], dtype=int)
        self.Wq = np.ascontiguousarray(self.K_rows @ ex.T / self.ip[:, None])
        Wv = self.C_rows @ ex.T / self.ip[:, None]
        self.Wv = np.ascontiguousarray(Wv) if np.any(Wv) else None

    def set_force(self, mbs, f) -> None:
        """The loads (object coordinates, a float array of length n)."""
        mbs.SetObjectParameter(self.obj, "forceVector", f)

    def _set(self, mbs) -> None:
        np.dot(self.D, self.x, out=self.vals)
        self.trip[:, 2] = self.vals
        self.mc.SetWithSparseMatrixCSR(self.n, self.n, self.trip, False)
        mbs.SetObjectParameter(self.obj, "stiffnessMatrix", self.mc)

    def start(self, mbs, omd: float) -> None:
        """Before the first step: every body spins up with Omega' (connectors at rest)."""
        self.x[0] = omd
        self.x[1:] = 0.0
        self.x[1:1 + self.n_body] = -omd
        self._prev[0] = None
        self._set(mbs)

    def updater(self, mbs, sd):
        """The per-step update ``upd(omd)`` as a closure (it runs once per step): set
        Omega' and the bodies' extrapolated scalars s_b for the next step."""
        x, D, vals, trip, mc, n, obj, term = self.x, self.D, self.vals, self.trip, self.mc, self.n, \
            self.obj, self.term
        x1, box = x[1:], self._prev
        set_matrix, set_param = mc.SetWithSparseMatrixCSR, mbs.SetObjectParameter
        dot, subtract, negative = np.dot, np.subtract, np.negative

        def set_values():
            dot(D, x, out=vals)
            trip[:, 2] = vals
            set_matrix(n, n, trip, False)
            set_param(obj, "stiffnessMatrix", mc)

        if not self.nodes:
            def upd_term(omd: float) -> None:
                if term and x[0] != omd:
                    x[0] = omd
                    set_values()
            return upd_term
        c_idx, Wq, Wv, nb = self.c_idx, self.Wq, self.Wv, self.n_body
        get_a, get_q, get_v = sd.GetODE2Coordinates_tt, sd.GetODE2Coordinates, sd.GetODE2Coordinates_t

        def upd(omd: float) -> None:
            # tau_b = -(K q + C v)[phi_b] of the connectors: s_b = c_b'' - tau_b / Ip_b
            sb = Wq @ get_q()          # then the connectors' -tau_B
            sb[:nb] += get_a()[c_idx]
            if Wv is not None:
                sb += Wv @ get_v()
            prev = box[0]
            box[0] = sb
            if prev is None:
                negative(sb, out=x1)
            else:       # -(2 s_n - s_(n-1))
                subtract(prev, sb + sb, out=x1)
            x[0] = omd
            set_values()
        return upd


def _ramp_pre_step(prob, ex, sch_om, sch_omd, sch_f, load_idx, D_pat, acc, circ, state, bar,
                   om_i: float):
    """The PreStep of a speed ramp on the full model: the step's loads as precomputed rows
    of the Omega' object's force vector (``sch_f``, object coordinates), the shaft's damping
    Omega G rescaled inside Exudyn (``MatrixContainer`` factor; a constant extra shaft
    damping ``D_pat`` is rebuilt instead), only where Omega changes, and the Omega' object's
    stiffness (``acc``, an OmegaDotObject)."""
    import exudyn as exu
    mbs = ex.mbs
    n_sh = ex.G_shaft_ex.shape[0]
    oms, omds = sch_om.tolist(), sch_omd.tolist()
    new_om = np.r_[sch_om[0] != om_i, sch_om[1:] != sch_om[:-1]].tolist()
    sd = mbs.systemData
    trip = triplets(ex.G_shaft_ex)
    mc = exu.MatrixContainer()
    shaft, extra, last_i = ex.shaft_object, ex.extra_object, prob.n_steps - 1
    update, acc_obj = acc.updater(mbs, sd), acc.obj
    has_force = len(load_idx) > 0

    def pre_step_ramp(mbs_, t):
        k = state["i"]
        k = last_i if k > last_i else k
        if new_om[k]:
            if D_pat is None:
                mc.SetWithSparseMatrixCSR(n_sh, n_sh, trip, False, oms[k])
                mbs.SetObjectParameter(shaft, "dampingMatrix", mc)
            else:
                mbs.SetObjectParameter(shaft, "dampingMatrix", D_pat.container(oms[k]))
            if circ:
                mbs.SetObjectParameter(extra, "stiffnessMatrix", ex.extra_stiffness_ex + oms[k] * ex.K_circ_ex)
        update(omds[k])
        if has_force:
            mbs.SetObjectParameter(acc_obj, "forceVector", sch_f[k])
        state["i"] += 1
        bar.tick()
        return True
    return pre_step_ramp


def run_exudyn_full(prob: LinearRunup, progress: bool = True, rel_tol: float = 1e-6,
                    sparse: bool = True, n_chunks: int | None = None,
                    bars: str = "ring", abs_tol: float = 1e-6) -> RunupResult:
    """Run ``prob`` on the full multibody model (see the module docstring)."""
    import exudyn as exu
    if bars not in BAR_FORMS:
        raise ValueError(f"bars must be one of {BAR_FORMS}, not {bars!r}")
    s = prob.system
    h = prob.spec.dt
    om0 = prob.spec.drive.from_rpm * RPM
    ex = build_exudyn(s.model, speed_rpm=om0 / RPM, system=s, assemble_mbs=False, bars=bars)
    mbs = ex.mbs
    # the loads as generalized forces of the Omega' object's force vector: unbalance forces
    # on the nodes' X, Y (paper v, w), torques on the spin coordinate c (paper phi)
    torque_nodes = sorted(set(prob.drive_nodes) | ({prob.spec.load_node} if prob.motor else set()))
    force_nodes = sorted({u.node for u in prob.unbalances})
    load_dofs = np.array([dof_index(nd, d) for nd in force_nodes for d in ("v", "w")]
                         + [dof_index(nd, "phi") for nd in torque_nodes], dtype=int)
    # the shaft's Omega G as a sparse pattern: one cheap update per step
    D_extra = ex.D_shaft_extra_ex if ex.D_shaft_extra_ex is not None else np.zeros_like(ex.G_shaft_ex)
    D_pat = SparsePattern(D_extra, ex.G_shaft_ex)
    # Omega' (K_acc - the rigid bodies' own term) on its own object over all nodes
    acc = OmegaDotObject(ex, prob.omega_dot_term, prob.omega_dot_sign)
    # ... and the shaft's banded FE matrices as sparse containers: Exudyn's residual and
    # mass matrix assembly then cost O(nnz) instead of O(n^2) per step
    mbs.SetObjectParameter(ex.shaft_object, "massMatrix", matrix_container(ex.M_shaft_ex))
    mbs.SetObjectParameter(ex.shaft_object, "stiffnessMatrix", matrix_container(ex.K_shaft_ex))
    mbs.SetObjectParameter(ex.shaft_object, "dampingMatrix", D_pat.container(om0))
    use_sensors = not prob.motor    # ramp: the history from Exudyn sensors, no state reads
    if use_sensors:
        ex.add_state_sensors()
    mbs.Assemble()
    finalize_mapping(ex)
    acc.finalize(ex)
    load_idx = acc.local(load_dofs)
    sd = mbs.systemData
    acc_update = acc.updater(mbs, sd)
    Me = prob.Me
    perm = ex.paper_permutation()

    def paper_state():
        return (np.asarray(sd.GetODE2Coordinates())[perm],
                np.asarray(sd.GetODE2Coordinates_t())[perm])

    n_save = prob.n_steps // prob.spec.save_every + 2
    rec_t = np.zeros(n_save)
    rec_q = np.zeros((n_save, s.n_dof))
    rec_v = np.zeros_like(rec_q)
    state = {"j": 0, "i": 0, "error": None}
    bar = Progress(prob.n_steps, "run-up (exudyn-full)", progress)
    mon = DivergenceMonitor(prob, "exudyn-full")
    spin = prob.e

    def relative(t, q):
        """q with the rigid spin angle removed from every phi."""
        ang = float(Me @ q) / prob.J if prob.motor else prob.spec.drive.angle(t)
        return q - ang * spin

    circ = ex.extra_object is not None and np.any(ex.K_circ_ex)

    last = [om0, 0.0]     # the shaft object was built at om0, the Omega' object at 0

    def apply(om, omd, f):
        # external forces only: the rigid inertial -M e Omega' of the relative (ramp)
        # formulation is produced by the true rotation here
        if not prob.motor:
            f = f + Me * omd
        if om != last[0]:          # constant-speed phases need no matrix update
            mbs.SetObjectParameter(ex.shaft_object, "dampingMatrix", D_pat.container(om))
        acc_update(omd)
        last[0], last[1] = om, omd
        if circ:
            mbs.SetObjectParameter(ex.extra_object, "stiffnessMatrix",
                                   ex.extra_stiffness_ex + om * ex.K_circ_ex)
        ex.omega = float(om)
        if len(load_idx):
            fx = np.zeros(acc.n)
            fx[load_idx] = f[load_dofs]
            acc.set_force(mbs, fx)

    if not prob.motor:   # the whole ramp's Omega, Omega' and loads in one vectorised schedule
        _, sch_om, sch_omd, _, S = prob.ramp_schedule()
        F = S @ prob.F.T + np.outer(sch_omd, Me)   # external forces only (see apply)
        sch_f = np.zeros((prob.n_steps, acc.n))
        sch_f[:, load_idx] = F[:, load_dofs]
        om_i, _, _, _ = prob.initial_inputs(*paper_state())
        pre_step_ramp = _ramp_pre_step(prob, ex, sch_om, sch_omd, sch_f, load_idx,
                                       D_pat if ex.D_shaft_extra_ex is not None else None,
                                       acc, circ, state, bar, om_i)

    parts = []

    def collect(c):
        t, Q, V = ex.sensor_states(remove_spin=False)
        if c > 0:
            t, Q, V = t[1:], Q[1:], V[1:]
        if len(t):
            om, ang = prob.kinematics_history(t, Q, V)
            mon.check_history(t, Q - np.outer(ang, spin), om)
        parts.append((t, Q, V))

    def pre_step(mbs, t):
        i = state["i"]
        need_state = prob.motor or i % prob.spec.save_every == 0
        q, v = paper_state() if need_state else (None, None)
        if i % prob.spec.save_every == 0 and state["j"] < n_save:
            j = state["j"]
            rec_t[j], rec_q[j], rec_v[j] = t - h, q, v
            state["j"] = j + 1
            if j % CHECK_EVERY == 0 and mon.bad(relative(t - h, q)) is not None:
                om_now = float(Me @ v) / prob.J if prob.motor else prob.spec.drive.omega(t - h)
                rel = relative(t - h, q)
                try:
                    mon.check(t - h, rel, om_now)
                except Exception as e:   # noqa: BLE001 (re-raised after the solver stops)
                    state["error"] = e
                return False
        if prob.motor:
            om, omd, _, f = prob.step_inputs_one(t, h, q, v)
        else:
            k = min(i, prob.n_steps - 1)
            om, omd, f = sch_om[k], sch_omd[k], sch_f[k]
        apply(om, omd, f)
        state["i"] = i + 1
        bar.tick()
        return True

    q0, v0 = paper_state()
    om_i, omd_i, _, f_i = prob.initial_inputs(q0, v0)
    apply(om_i, omd_i, f_i)   # loads for the initial accelerations
    acc.start(mbs, omd_i)
    mbs.SetPreStepUserFunction(pre_step_ramp if use_sensors else pre_step)
    settings = runup_settings(prob, rel_tol, abs_tol=abs_tol)
    settings.linearSolver.solverType = (exu.LinearSolverType.EigenSparse if sparse
                                        else exu.LinearSolverType.EXUdense)

    def on_failure(t):
        if state["error"] is not None:
            raise state["error"]
        q, v = paper_state()
        om = float(Me @ v) / prob.J if prob.motor else prob.spec.drive.omega(t)
        rel = relative(t, q)
        if mon.bad(rel) is not None:
            mon.check(t, rel, om)

    def omega_at(t):
        q, v = paper_state()
        return float(Me @ v) / prob.J if prob.motor else prob.spec.drive.omega(t)

    t0 = time.perf_counter()
    try:
        stats = solve_in_chunks(mbs, settings, prob, "exudyn-full", chunk_ranges(prob, n_chunks),
                                omega_at, after_chunk=collect if use_sensors else None,
                                on_failure=on_failure)
    finally:
        bar.close()
    if state["error"] is not None:
        raise state["error"]
    wall = time.perf_counter() - t0
    if not prob.motor:
        ex.omega = float(sch_om[-1])     # as the per-step PreStep left it
    if use_sensors:
        t, q, v = (np.concatenate([p_[k] for p_ in parts]) for k in range(3))
    else:
        j = state["j"]
        if j < n_save:  # the final state (like Exudyn's sensors, which always write the end)
            q, v = paper_state()
            rec_t[j], rec_q[j], rec_v[j] = prob.n_steps * h, q, v
            j += 1
        t, q, v = rec_t[:j], rec_q[:j], rec_v[:j]
    om, ang = prob.kinematics_history(t, q, v)
    q = q - np.outer(ang, prob.e)
    v = v - np.outer(om, prob.e)
    mon.check_history(t, q, om)
    return RunupResult(t=t, speed=om, angle=ang, q=q, v=v, engine="exudyn-full",
                       n_steps=prob.n_steps, wall_time=wall, dt=h,
                       meta=dict(stats, exudyn=ex, bars=bars, warnings=prob.warnings))
