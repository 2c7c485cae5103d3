"""One add-function per kind of item of the Exudyn rotor (after Exudyn's own ``Create*``
helpers in ``mainSystemExtensions.py``): each checks its arguments, adds its markers and
objects to ``ex.mbs``, records them in the :class:`~exudyn_rotor.exudyn_build.rotor.ExudynRotor`
handles and returns them. :func:`~exudyn_rotor.exudyn_build.build.build_exudyn` calls them
in order: nodes, shaft, rigid bodies, ground + bearings, armature couplings, end bars (per
bar or per ring), linear extras.
"""
from __future__ import annotations

import numpy as np

from ..assembly.acceleration import acceleration_stiffness
from ..assembly.end_bars import bars as end_bars
from ..assembly.end_bars import skew
from ..model.errors import ModelError
from . import mapping
from .rotor import ExudynRotor

BAR_FORMS = ("per-bar", "ring")


def _exu():
    import exudyn as exu
    import exudyn.itemInterface as ii
    return exu, ii


def _finite_matrix(ex: ExudynRotor, A, shape, key: str) -> np.ndarray:
    A = np.asarray(A, float)
    if A.shape != shape or not np.all(np.isfinite(A)):
        raise ModelError(ex.model.source, key, f"matrix of shape {A.shape} (or non-finite)",
                         f"a finite {shape[0]} x {shape[1]} matrix")
    return A


def add_nodes(ex: ExudynRotor) -> dict:
    """One NodeRigidBodyRxyz (+ MarkerNodeRigid) per paper node at Exudyn (0, 0, x),
    initial angle rates [0, 0, omega]. Returns ``ex.nodes``."""
    _, ii = _exu()
    if ex.nodes:
        raise ValueError("add_nodes: the nodes were already added")
    X = ex.model.node_x()
    v0 = [0.0, 0.0, 0.0, 0.0, 0.0, float(ex.omega)]
    for nd in range(1, ex.model.n_nodes + 1):
        pos = mapping.to_exudyn_vector([X[nd - 1], 0.0, 0.0])
        ex.nodes[nd] = ex.mbs.AddNode(ii.NodeRigidBodyRxyz(
            name=f"paper_node_{nd}", referenceCoordinates=list(pos) + [0.0, 0.0, 0.0],
            initialCoordinates=[0.0] * 6, initialVelocities=v0))
        ex.node_markers[nd] = ex.mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=ex.nodes[nd]))
    return ex.nodes


def add_shaft(ex: ExudynRotor, extra_shaft_damping=None) -> int:
    """The shaft as ONE ObjectGenericODE2 on the shaft nodes: FE mass and stiffness of
    part ``"shaft"`` and the damping Omega G (+ optional constant extra shaft damping,
    paper order). Also stores the shaft's K and K_acc (Omega' term) in Exudyn coordinates."""
    _, ii = _exu()
    model, sysm = ex.model, ex.system
    n_sh = model.n_shaft_nodes
    if not all(i in ex.nodes for i in range(1, n_sh + 1)):
        raise ValueError("add_shaft: add the nodes first (add_nodes)")
    sh = sysm.parts["shaft"]
    ns = 6 * n_sh
    P = mapping.block_permutation(n_sh)
    M_ex = P @ sh.M[:ns, :ns] @ P.T
    ex.M_shaft_ex = M_ex
    ex.K_shaft_ex = P @ sh.K[:ns, :ns] @ P.T
    ex.G_shaft_ex = P @ sh.G[:ns, :ns] @ P.T
    ex.K_acc_shaft_ex = P @ acceleration_stiffness(sh.G[:ns, :ns]) @ P.T
    if extra_shaft_damping is not None:
        D = _finite_matrix(ex, extra_shaft_damping, (model.n_dof, model.n_dof), "extra_shaft_damping")
        ex.D_shaft_extra_ex = P @ D[:ns, :ns] @ P.T
    D_ex = ex.omega * ex.G_shaft_ex + (ex.D_shaft_extra_ex if ex.D_shaft_extra_ex is not None else 0.0)
    ex.shaft_nodes = list(range(1, n_sh + 1))
    ex.shaft_object = ex.mbs.AddObject(ii.ObjectGenericODE2(
        name="shaft", nodeNumbers=[ex.nodes[i] for i in ex.shaft_nodes],
        massMatrix=M_ex, stiffnessMatrix=ex.K_shaft_ex, dampingMatrix=np.asarray(D_ex, float),
        visualization=ii.VObjectGenericODE2(show=False)))
    return ex.shaft_object


def add_rigid_body(ex: ExudynRotor, node: int, mass: float, polar: float, diametral: float,
                   name: str) -> int:
    """One ObjectRigidBody on paper node ``node``: mass [kg], inertia [Id, Id, Ip] [kg m^2]
    about the body's own Z (= rotor axis)."""
    _, ii = _exu()
    if node not in ex.nodes:
        raise ValueError(f"add_rigid_body: node {node} has no Exudyn node")
    vals = (float(mass), float(polar), float(diametral))
    if not all(np.isfinite(v) and v >= 0 for v in vals):
        raise ModelError(ex.model.source, name, f"mass/inertia {vals}", "finite, non-negative values")
    return ex.mbs.AddObject(ii.ObjectRigidBody(
        name=name, nodeNumber=ex.nodes[node], mass=vals[0],
        inertia=[vals[2], vals[2], vals[1], 0.0, 0.0, 0.0], centerOfMass=[0.0, 0.0, 0.0],
        visualization=ii.VObjectRigidBody(show=False)))


def add_rigid_bodies(ex: ExudynRotor) -> dict:
    """Disks, armature segments and end rings as rigid bodies. Returns
    {"disks": ex.disk_bodies, "armature": ex.armature_bodies, "rings": ex.ring_bodies}."""
    model = ex.model
    for d in model.disks:
        ex.disk_bodies.setdefault(d.node, []).append(
            add_rigid_body(ex, d.node, d.mass, d.polar_inertia, d.diametral_inertia, f"disk{d.node}"))
    a = model.armature
    if a is not None:
        for nd in a.nodes:
            ex.armature_bodies[nd] = add_rigid_body(ex, nd, a.m_D, a.I_0D, a.I_D, f"armature{nd}")
    for r in model.rings:
        ex.ring_bodies[r.node] = add_rigid_body(ex, r.node, r.m_P, r.I_0P, r.I_P, f"ring_{r.side}")
        ex.ring_nodes[r.side] = r.node
    return {"disks": ex.disk_bodies, "armature": ex.armature_bodies, "rings": ex.ring_bodies}


def body_on(ex: ExudynRotor, node: int) -> int:
    """A rigid body carried by paper node ``node``, to attach offset markers to."""
    if node in ex.armature_bodies:
        return ex.armature_bodies[node]
    if node in ex.ring_bodies:
        return ex.ring_bodies[node]
    if node in ex.disk_bodies:
        return ex.disk_bodies[node][0]
    raise ModelError(ex.model.source, f"node {node}",
                     "an end bar or coupling is attached to a node that carries no rigid body",
                     "bars between an armature body and an end ring")


def add_body_marker(ex: ExudynRotor, node: int, point_paper, frame=None) -> int:
    """MarkerBodyRigid on the body of ``node`` at a paper-frame point [m]; its axes =
    ``frame`` (columns in body-local = Exudyn reference axes), the connector's joint frame."""
    exu, ii = _exu()
    X = ex.model.node_x()
    p = np.asarray(point_paper, float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"add_body_marker: point {point_paper!r} is not a finite 3-vector")
    local = mapping.to_exudyn_vector(p - [X[node - 1], 0.0, 0.0])
    R = np.eye(3) if frame is None else np.asarray(frame, float)
    return ex.mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body_on(ex, node),
                                               localHT=exu.HT(rotation=R.tolist(), translation=list(local))))


def add_connector(ex: ExudynRotor, m0: int, m1: int, K6e, C6e=None, name: str = "") -> int:
    """RigidBodySpringDamper between two markers (6x6 stiffness/damping in the joint frame,
    Exudyn order [X Y Z rotX rotY rotZ]), useIntrinsicFormulation=False."""
    _, ii = _exu()
    K = _finite_matrix(ex, K6e, (6, 6), f"{name} stiffness")
    C = np.zeros((6, 6)) if C6e is None else _finite_matrix(ex, C6e, (6, 6), f"{name} damping")
    return ex.mbs.AddObject(ii.ObjectConnectorRigidBodySpringDamper(
        name=name, markerNumbers=[m0, m1], stiffness=K, damping=C, useIntrinsicFormulation=False,
        visualization=ii.VObjectConnectorRigidBodySpringDamper(show=False)))


def add_bearings(ex: ExudynRotor) -> dict:
    """Ground + one connector per bearing (ground marker -> node), with the bearing's 6x6 K
    and the translational block of C; rotational damping of the tilt RATES goes into a
    one-node GenericODE2 (the connector would damp the full angular velocity, which
    contains Omega x tilt). Torsional bearing terms are refused at speed. Returns ex.bearings."""
    exu, ii = _exu()
    model, mbs = ex.model, ex.mbs
    X = model.node_x()
    if ex.ground < 0:
        ex.ground = mbs.AddObject(ii.ObjectGround(visualization=ii.VObjectGround(show=False)))
    for bg in model.bearings:
        nd = bg.node
        if nd not in ex.ground_markers:
            pos = mapping.to_exudyn_vector([X[nd - 1], 0.0, 0.0])
            ex.ground_markers[nd] = mbs.AddMarker(ii.MarkerBodyRigid(
                bodyNumber=ex.ground, localHT=exu.HT(rotation=np.eye(3).tolist(), translation=list(pos))))
        name = bg.name
        k = 2
        while name in ex.bearings:
            name = f"{bg.name}_{k}"; k += 1
        if ex.omega != 0.0 and (np.any(bg.K[3, :]) or np.any(bg.K[:, 3]) or np.any(bg.C[3, :])
                                or np.any(bg.C[:, 3])):
            raise ModelError(model.source, f"bearing {bg.name!r} (node {nd})",
                             "has torsional (phi) stiffness or damping to ground, which a spinning "
                             "rotor cannot have", "k_phi = c_phi = 0, or speed_rpm = 0")
        Ce = mapping.node_matrix_to_exudyn(bg.C)
        Ce_conn = Ce.copy()
        Ce_conn[3:, :] = 0.0
        Ce_conn[:, 3:] = 0.0
        ex.bearings[name] = add_connector(ex, ex.ground_markers[nd], ex.node_markers[nd],
                                          mapping.node_matrix_to_exudyn(bg.K), Ce_conn,
                                          name=f"bearing_{name}")
        if np.any(Ce != Ce_conn):
            z6 = np.zeros((6, 6))
            ex.bearing_rotational_damping[name] = mbs.AddObject(ii.ObjectGenericODE2(
                name=f"bearing_{name}_rotational_damping", nodeNumbers=[ex.nodes[nd]],
                massMatrix=z6, stiffnessMatrix=z6, dampingMatrix=Ce - Ce_conn,
                visualization=ii.VObjectGenericODE2(show=False)))
    return ex.bearings


def add_couplings(ex: ExudynRotor) -> dict:
    """Armature couplings (eq. 8): one connector per neighbouring pair, both markers at the
    mid-point on the axis, stiffness diag(k_ax, k_t, k_oh, k_oh) (paper u, phi, theta, psi).
    Returns ex.couplings."""
    model = ex.model
    a = model.armature
    if a is None:
        return ex.couplings
    X = model.node_x()
    kts = a.pair_torsion_stiffness(model.p[0], model.p[1])
    for j, kt in enumerate(kts):
        ni, nj = a.nodes[j], a.nodes[j + 1]
        mid = [0.5 * (X[ni - 1] + X[nj - 1]), 0.0, 0.0]
        k6p = np.diag([a.k_ax, 0.0, 0.0, kt, a.k_oh, a.k_oh])
        ex.couplings[(ni, nj)] = add_connector(ex, add_body_marker(ex, ni, mid), add_body_marker(ex, nj, mid),
                                               mapping.node_matrix_to_exudyn(k6p), name=f"coupling_{ni}_{nj}")
        ex.axis_connectors.append((ni, nj, k6p, np.zeros((6, 6))))
    return ex.couplings


def bar_frame(beta: float) -> np.ndarray:
    """Columns: the bar's xi (axial), eta (radial), zeta (tangential) axes in Exudyn axes."""
    C, S = np.cos(beta), np.sin(beta)
    return np.column_stack([mapping.to_exudyn_vector([1.0, 0.0, 0.0]),
                            mapping.to_exudyn_vector([0.0, C, S]),
                            mapping.to_exudyn_vector([0.0, -S, C])])


def add_bar_connectors(ex: ExudynRotor) -> dict:
    """End bars (eqs 12-15, 21), one connector per bar: markers on the packet body and the
    ring body at the bar's coupling point, joint frame = the bar's frame, stiffness
    diag(k_xi, k_eta, k_zeta, k_xixi, k_etaeta, k_zetazeta). Returns ex.bar_connectors."""
    for b in end_bars(ex.model):
        frame = bar_frame(b.beta)
        m0 = add_body_marker(ex, b.packet_node, b.point, frame)
        m1 = add_body_marker(ex, b.ring_node, b.point, frame)
        ex.bar_markers[(b.side, b.index)] = (m0, m1)
        ex.bar_connectors[(b.side, b.index)] = add_connector(ex, m0, m1, np.diag(b.k),
                                                             name=f"bar_{b.side}_{b.index}")
    ex.bar_form = "per-bar"
    return ex.bar_connectors


def ring_stiffness(model, side: str) -> tuple[np.ndarray, int, int, np.ndarray]:
    """(K6 [paper u v w phi theta psi order], packet node, ring node, reference point):
    the summed linear stiffness of all bars of ``side`` about the reference point (the
    ring node on the axis). A bar at point P (r = P - ref) strains with the relative
    displacement d + dtheta x r and the relative rotation dtheta, so
    K6 = sum_i T_i^T blockdiag(K_t,i, K_r,i) T_i, T_i = [[I, -skew(r_i)], [0, I]]
    (K_t, K_r the bar's rotated diagonal stiffnesses, eqs 13-14)."""
    from ..assembly.end_bars import rotated_diag
    X = model.node_x()
    sel = [b for b in end_bars(model) if b.side == side]
    if not sel:
        raise ModelError(model.source, f"end bars {side!r}", "has no bars", "bars on both sides")
    pk = {b.packet_node for b in sel}
    rg = {b.ring_node for b in sel}
    if len(pk) != 1 or len(rg) != 1:
        raise ModelError(model.source, f"end bars {side!r}", "connect more than two bodies",
                         "all bars of one side between one packet body and one ring (or bars='per-bar')")
    ring = rg.pop()
    ref = np.array([X[ring - 1], 0.0, 0.0])
    K6 = np.zeros((6, 6))
    for b in sel:
        Kb = np.zeros((6, 6))
        Kb[:3, :3] = rotated_diag(b.k[0], b.k[1], b.k[2], b.beta)
        Kb[3:, 3:] = rotated_diag(b.k[3], b.k[4], b.k[5], b.beta)
        T = np.eye(6)
        T[:3, 3:] = -skew(b.point - ref)
        K6 += T.T @ Kb @ T
    # paper order (u v w | phi theta psi) is (translations | rotations) already
    return K6, pk.pop(), ring, ref


def add_ring_connectors(ex: ExudynRotor) -> dict:
    """End bars as ONE connector per ring, exactly equivalent for linear bars between two
    rigid bodies: both markers at the ring node on the axis, body axes, the summed 6x6
    stiffness of :func:`ring_stiffness`. Returns ex.ring_connectors {side: connector}."""
    eb = ex.model.end_bars
    if eb is None:
        return ex.ring_connectors
    for s in eb.sides:
        K6, packet, ring, ref = ring_stiffness(ex.model, s.side)
        m0 = add_body_marker(ex, packet, ref)
        m1 = add_body_marker(ex, ring, ref)
        ex.ring_markers[s.side] = (m0, m1)
        ex.ring_connectors[s.side] = add_connector(ex, m0, m1, mapping.node_matrix_to_exudyn(K6),
                                                   name=f"ring_bars_{s.side}")
        ex.axis_connectors.append((packet, ring, K6, np.zeros((6, 6))))
    ex.bar_form = "ring"
    return ex.ring_connectors


def add_linear_extras(ex: ExudynRotor, include_model_damping: bool = True, extra_damping=None,
                      extra_stiffness=None) -> int | None:
    """The model's own external/internal damping (D_ext, D_int, Omega K_circ) and optional
    linear extras (paper order, n_dof x n_dof) as a second ObjectGenericODE2 over all
    nodes. Returns ex.extra_object (None if there is nothing to add)."""
    _, ii = _exu()
    model, sysm = ex.model, ex.system
    n = model.n_dof
    De_p = np.zeros((n, n))
    Ke_p = np.zeros((n, n))
    Kc_p = np.zeros((n, n))
    if include_model_damping:
        De_p += sysm.D - sysm.parts["bearings"].C       # external (non-rotating) damping
        De_p += sysm.D_int                               # internal (rotating) damping ...
        Kc_p += sysm.K_circ                              # ... and its circulatory stiffness
    if extra_damping is not None:
        De_p += _finite_matrix(ex, extra_damping, (n, n), "extra_damping")
    if extra_stiffness is not None:
        Ke_p += _finite_matrix(ex, extra_stiffness, (n, n), "extra_stiffness")
    if not (np.any(De_p) or np.any(Ke_p) or np.any(Kc_p)):
        return None
    Pa = mapping.block_permutation(model.n_nodes)
    ex.extra_damping_ex = Pa @ De_p @ Pa.T
    ex.extra_stiffness_ex = Pa @ Ke_p @ Pa.T
    ex.K_circ_ex = Pa @ Kc_p @ Pa.T
    ex.extra_object = ex.mbs.AddObject(ii.ObjectGenericODE2(
        name="linear_extras", nodeNumbers=[ex.nodes[i] for i in range(1, model.n_nodes + 1)],
        massMatrix=np.zeros((n, n)), stiffnessMatrix=ex.extra_stiffness_ex + ex.omega * ex.K_circ_ex,
        dampingMatrix=ex.extra_damping_ex, visualization=ii.VObjectGenericODE2(show=False)))
    return ex.extra_object
