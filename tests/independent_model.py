"""Independent second implementation of the squirrel-cage rotor's M, G, K (cross-check).

Written from the paper alone (Hajžman, Byrtus, Zeman, *Development of the basic
dynamical model of a squirrel cage motor*, sections 2.1-2.5, eqs 1-17 and 21) and the
project's documented conventions (README.md, models/README.md), WITHOUT reading
``exudyn_rotor/assembly`` or ``exudyn_rotor/analysis``. Only the model data
(:class:`exudyn_rotor.model.schema.RotorModel`) is shared with the project.

The style deliberately differs from a block-formula assembly:

* **Shaft element (section 2.1, eq. 1)** — the Rayleigh element is not taken from a
  closed-form table: its matrices are obtained by *numerical Gauss integration of the
  energy expressions* over the element, with linear shape functions for u, phi and
  Hermite cubics for v, w::

      T = 1/2 int [ rho A (u'^2 + v'^2 + w'^2) + rho J phi'^2 + rho I (theta'^2 + psi'^2) ] dx   (dots = time rates)
      U = 1/2 int [ E A u_x^2 + G J phi_x^2 + E I (v_xx^2 + w_xx^2) ] dx
      gyroscopic (unit spin, from the spinning section's polar inertia rho J per length):
      generalised force_i = int rho J ( N_theta,i psi' - N_psi,i theta' ) dx

  with psi = +dv/dx, theta = -dw/dx, I = pi (D^4 - d^4)/64, J = 2 I, A = pi (D^2 - d^2)/4.
  The gyroscopic sign is the distributed form of the disk's G[theta, psi] = +I_p of eq. 5
  (angular momentum of a tilted spinning body: H_y = I_p Omega psi, H_z = -I_p Omega theta).
* **Rigid bodies (eqs 4, 5, 10, 11)** — diag mass and the 2x2 gyroscopic block.
* **Armature coupling (eq. 8)** — per pair k_ax on u, k_t on phi, k_oh on theta and psi,
  k_t = k_T1 p1 for the outer pairs and k_T2 p2 for the inner ones (eq. 19).
* **End bars (eqs 12-15, 21)** — each bar's 12x12 stiffness is built from the
  *point-displacement transformation* of the two rigid bodies: a point at lever arm r
  from a node moves by d = t + omega x r (t = [u v w], omega = [phi theta psi]), the bar
  spring sees  Delta d = d_packet(P) - d_ring(P)  and  Delta omega = omega_packet - omega_ring,
  and its energy is  1/2 Delta d^T K_t Delta d + 1/2 Delta omega^T K_r Delta omega  with
  K_t = sum_a k_a e_a e_a^T over the local axes xi = e_x, eta = (0, cos b, sin b),
  zeta = (0, -sin b, cos b). :func:`bar_stiffness_eq12` writes eq. 12 literally, for the
  test that both are the same matrix.
* **Global system (eqs 16, 17)** — nodes 1..N shaft, N+1 left ring, N+2 right ring.

Units: SI (m, kg, N, rad); G is for unit spin (the term in the equations is omega G).
"""
from __future__ import annotations

import numpy as np

NDOF_NODE = 6
U, V, W, PHI, THETA, PSI = range(6)


# --------------------------------------------------------------------------- shaft
def _section(D: float, d: float) -> tuple[float, float, float]:
    """Area A [m^2], diametral area moment I [m^4], polar moment J = 2 I [m^4]."""
    A = np.pi * (D ** 2 - d ** 2) / 4.0
    I = np.pi * (D ** 4 - d ** 4) / 64.0
    return A, I, 2.0 * I


def _shape_rows(s: float, L: float):
    """Rows mapping the 12 element coordinates (eq. 1) to fields at s = x/L in [0, 1].

    Returns a dict of 12-vectors: u, v, w, phi, theta, psi (values) and u_x, phi_x,
    v_xx, w_xx (derivatives with respect to x [1/m, 1/m^2]).
    """
    # linear
    l1, l2 = 1.0 - s, s
    dl1, dl2 = -1.0 / L, 1.0 / L
    # Hermite cubics for value/slope (dimensional slope functions)
    h1 = 1 - 3 * s ** 2 + 2 * s ** 3
    h2 = L * (s - 2 * s ** 2 + s ** 3)
    h3 = 3 * s ** 2 - 2 * s ** 3
    h4 = L * (-s ** 2 + s ** 3)
    dh1 = (-6 * s + 6 * s ** 2) / L
    dh2 = 1 - 4 * s + 3 * s ** 2
    dh3 = (6 * s - 6 * s ** 2) / L
    dh4 = -2 * s + 3 * s ** 2
    ddh1 = (-6 + 12 * s) / L ** 2
    ddh2 = (-4 + 6 * s) / L
    ddh3 = (6 - 12 * s) / L ** 2
    ddh4 = (-2 + 6 * s) / L

    def row(pairs):
        r = np.zeros(12)
        for idx, val in pairs:
            r[idx] = val
        return r

    a, b = 0, 6  # node offsets within the element vector
    # v = h1 v1 + h2 psi1 + h3 v2 + h4 psi2        (psi = +dv/dx)
    # w = h1 w1 - h2 th1 + h3 w2 - h4 th2          (theta = -dw/dx)
    rows = {
        "u": row([(a + U, l1), (b + U, l2)]),
        "u_x": row([(a + U, dl1), (b + U, dl2)]),
        "phi": row([(a + PHI, l1), (b + PHI, l2)]),
        "phi_x": row([(a + PHI, dl1), (b + PHI, dl2)]),
        "v": row([(a + V, h1), (a + PSI, h2), (b + V, h3), (b + PSI, h4)]),
        "w": row([(a + W, h1), (a + THETA, -h2), (b + W, h3), (b + THETA, -h4)]),
        "v_xx": row([(a + V, ddh1), (a + PSI, ddh2), (b + V, ddh3), (b + PSI, ddh4)]),
        "w_xx": row([(a + W, ddh1), (a + THETA, -ddh2), (b + W, ddh3), (b + THETA, -ddh4)]),
    }
    rows["psi"] = row([(a + V, dh1), (a + PSI, dh2), (b + V, dh3), (b + PSI, dh4)])
    rows["theta"] = -row([(a + W, dh1), (a + THETA, -dh2), (b + W, dh3), (b + THETA, -dh4)])
    return rows


def shaft_element(L: float, D: float, d: float, E: float, Gmod: float, rho: float,
                  n_gauss: int = 6):
    """Rayleigh shaft element (M, G, K), 12x12 each, by Gauss integration of the energies.

    L element length [m], D/d outer/inner diameter [m], E, Gmod [Pa], rho [kg/m^3].
    The integrands are polynomials of degree <= 6 in x, integrated exactly by n_gauss >= 4.
    """
    A, I, J = _section(D, d)
    xg, wg = np.polynomial.legendre.leggauss(n_gauss)
    M = np.zeros((12, 12))
    G = np.zeros((12, 12))
    K = np.zeros((12, 12))
    for xi, wi in zip(xg, wg):
        s = 0.5 * (xi + 1.0)
        dx = 0.5 * wi * L
        r = _shape_rows(s, L)
        M += dx * (rho * A * (np.outer(r["u"], r["u"]) + np.outer(r["v"], r["v"])
                              + np.outer(r["w"], r["w"]))
                   + rho * J * np.outer(r["phi"], r["phi"])
                   + rho * I * (np.outer(r["theta"], r["theta"]) + np.outer(r["psi"], r["psi"])))
        K += dx * (E * A * np.outer(r["u_x"], r["u_x"]) + Gmod * J * np.outer(r["phi_x"], r["phi_x"])
                   + E * I * (np.outer(r["v_xx"], r["v_xx"]) + np.outer(r["w_xx"], r["w_xx"])))
        G += dx * rho * J * (np.outer(r["theta"], r["psi"]) - np.outer(r["psi"], r["theta"]))
    return M, G, K


# --------------------------------------------------------------------------- rigid bodies
def rigid_body(m: float, I_polar: float, I_diam: float):
    """6x6 mass (eqs 4, 10) and unit-spin gyroscopic matrix (eqs 5, 11) [kg, kg m^2]."""
    M = np.diag([m, m, m, I_polar, I_diam, I_diam])
    G = np.zeros((6, 6))
    G[THETA, PSI] = I_polar
    G[PSI, THETA] = -I_polar
    return M, G


def armature_pair(k_ax: float, k_t: float, k_oh: float) -> np.ndarray:
    """Eq. 8: 12x12 coupling of two consecutive armature bodies [N/m, N m/rad]."""
    k6 = np.diag([k_ax, 0.0, 0.0, k_t, k_oh, k_oh])
    return np.block([[k6, -k6], [-k6, k6]])


# --------------------------------------------------------------------------- end bars
def skew(r) -> np.ndarray:
    """[r]x with [r]x a = r x a; equals eq. 15's R_i for r = [x_i, y_i, z_i]."""
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def bar_axes(beta: float) -> np.ndarray:
    """Rows: unit vectors xi (axial), eta (radial), zeta (tangential) at angle beta."""
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def bar_stiffness_point(beta: float, k6, r_packet, r_ring) -> np.ndarray:
    """One bar's 12x12 stiffness on [q_packet, q_ring] by point-displacement transformation.

    k6 = (k_xi, k_eta, k_zeta, k_xixi, k_etaeta, k_zetazeta) [N/m, N m/rad] (already
    scaled); r_packet, r_ring: lever arms [m] from the packet node and the ring node to the
    coupling point.
    """
    T = bar_axes(beta)
    # relative translation of the coupling point (packet minus ring), local axes
    # d = t + omega x r = t - [r]x omega
    Bt = np.hstack([np.eye(3), -skew(r_packet), -np.eye(3), skew(r_ring)])
    Br = np.hstack([np.zeros((3, 3)), np.eye(3), np.zeros((3, 3)), -np.eye(3)])
    Lt = T @ Bt
    Lr = T @ Br
    kt = np.asarray(k6[:3], float)
    kr = np.asarray(k6[3:], float)
    return Lt.T @ (kt[:, None] * Lt) + Lr.T @ (kr[:, None] * Lr)


def bar_stiffness_eq12(beta: float, k6, r_packet, r_ring) -> np.ndarray:
    """Eq. 12 literally, with K_t, K_r of eqs 13, 14 and R of eq. 15."""
    C, S = np.cos(beta), np.sin(beta)
    kx, ke, kz, kxx, kee, kzz = k6
    Kt = np.array([[kx, 0, 0],
                   [0, ke * C ** 2 + kz * S ** 2, ke * C * S - kz * S * C],
                   [0, ke * C * S - kz * S * C, ke * S ** 2 + kz * C ** 2]])
    Kr = np.array([[kxx, 0, 0],
                   [0, kee * C ** 2 + kzz * S ** 2, kee * C * S - kzz * S * C],
                   [0, kee * C * S - kzz * S * C, kee * S ** 2 + kzz * C ** 2]])
    RL = skew(r_packet)
    R17 = skew(r_ring)
    return np.block([
        [Kt, Kt @ RL.T, -Kt, -Kt @ R17.T],
        [RL @ Kt, RL @ Kt @ RL.T + Kr, -RL @ Kt, -RL @ Kt @ R17.T - Kr],
        [-Kt, -Kt @ RL.T, Kt, Kt @ R17.T],
        [-R17 @ Kt, -R17 @ Kt @ RL.T - Kr, R17 @ Kt, R17 @ Kt @ R17.T + Kr],
    ])


P3_EXPONENTS = np.array([1, 2, 3, 1, 1, 1])  # eq. 21


def bar_list(model):
    """All bars as tuples (packet_node, ring_node, beta, k6_scaled, r_packet, r_ring).

    beta_i = offset + 2 pi (i-1)/count from +y towards +z; P_i at axial fraction
    coupling_point from x_packet to x_ring and radius interpolated likewise;
    k6_scaled = scale_i * k0 / p3**(1,2,3,1,1,1) (eq. 21).
    """
    eb = model.end_bars
    xs = np.asarray(model.shaft.node_x, float)
    ring_x = {r.node: r.x for r in model.rings}
    c = eb.coupling_point
    rad = eb.radius_packet + c * (eb.radius_ring - eb.radius_packet)
    p3 = float(model.p[2])
    out = []
    for side in eb.sides:
        xP = side.x_packet + c * (side.x_ring - side.x_packet)
        k0 = np.asarray(side.stiffness, float) / p3 ** P3_EXPONENTS
        X_pk = np.array([xs[side.packet_node - 1], 0.0, 0.0])
        X_rg = np.array([ring_x[side.ring_node], 0.0, 0.0])
        for i in range(eb.count):
            beta = eb.angle_offset + 2.0 * np.pi * i / eb.count
            P = np.array([xP, rad * np.cos(beta), rad * np.sin(beta)])
            out.append((side.packet_node, side.ring_node, beta, side.scale[i] * k0,
                        P - X_pk, P - X_rg))
    return out


# --------------------------------------------------------------------------- global
def _sl(node: int) -> slice:
    return slice(NDOF_NODE * (node - 1), NDOF_NODE * node)


def _add2(A: np.ndarray, n1: int, n2: int, blk: np.ndarray) -> None:
    idx = np.r_[NDOF_NODE * (n1 - 1) + np.arange(6), NDOF_NODE * (n2 - 1) + np.arange(6)]
    A[np.ix_(idx, idx)] += blk


def global_matrices(model):
    """(M, G, K) of eq. 17, each n x n with n = 6 * (N shaft nodes + rings), eq. 16 order.

    Only the Rayleigh shaft (shear_deformation = false) is implemented.
    """
    sh = model.shaft
    if sh.shear:
        raise NotImplementedError("independent model: Rayleigh shaft only")
    n = NDOF_NODE * (sh.n_nodes + len(model.rings))
    M = np.zeros((n, n))
    G = np.zeros((n, n))
    K = np.zeros((n, n))
    mat = sh.material
    x = np.asarray(sh.node_x, float)
    # eqs 1-3: shaft elements
    for e in range(sh.n_elements):
        Me, Ge, Ke = shaft_element(x[e + 1] - x[e], sh.outer_d[e], sh.inner_d[e],
                                   mat.E, mat.G, mat.rho)
        for A, B in ((M, Me), (G, Ge), (K, Ke)):
            _add2(A, e + 1, e + 2, B)
    # plain disks (same form as eqs 4, 5)
    for dk in model.disks:
        Md, Gd = rigid_body(dk.mass, dk.polar_inertia, dk.diametral_inertia)
        M[_sl(dk.node), _sl(dk.node)] += Md
        G[_sl(dk.node), _sl(dk.node)] += Gd
    # bearings: 6x6 blocks on their node
    for b in model.bearings:
        K[_sl(b.node), _sl(b.node)] += b.K
    # eqs 4-8, 19: armature bodies and couplings
    arm = model.armature
    if arm is not None:
        Mb, Gb = rigid_body(arm.m_D, arm.I_0D, arm.I_D)
        for nd in arm.nodes:
            M[_sl(nd), _sl(nd)] += Mb
            G[_sl(nd), _sl(nd)] += Gb
        npair = len(arm.nodes) - 1
        for j in range(npair):
            outer = j in (0, npair - 1)
            kt = arm.k_T1 * model.p[0] if outer else arm.k_T2 * model.p[1]
            _add2(K, arm.nodes[j], arm.nodes[j + 1], armature_pair(arm.k_ax, kt, arm.k_oh))
    # eqs 9-11: rings
    for r in model.rings:
        Mr, Gr = rigid_body(r.m_P, r.I_0P, r.I_P)
        M[_sl(r.node), _sl(r.node)] += Mr
        G[_sl(r.node), _sl(r.node)] += Gr
    # eqs 12-15, 21: end bars (K_V)
    if model.end_bars is not None:
        for pk, rg, beta, k6, rp, rr in bar_list(model):
            _add2(K, pk, rg, bar_stiffness_point(beta, k6, rp, rr))
    return M, G, K


def soften_lateral(model, K: np.ndarray, e: int, share: float) -> np.ndarray:
    """A copy of the global K with shaft element ``e``'s (0-based) bending stiffness (the v,
    w, theta, psi rows and columns of both its nodes) lowered by ``share`` (0.4 = 40 %
    softer): a local stiffness loss for the loop's localisation tests."""
    sh = model.shaft
    Ke = shaft_element(sh.node_x[e + 1] - sh.node_x[e], sh.outer_d[e], sh.inner_d[e],
                       sh.material.E, sh.material.G, sh.material.rho)[2]
    lat = np.zeros(12, bool)
    lat[[1, 2, 4, 5, 7, 8, 10, 11]] = True
    ix = np.ix_(np.arange(6 * e, 6 * e + 12), np.arange(6 * e, 6 * e + 12))
    K = K.copy()
    K[ix] -= share * np.where(np.outer(lat, lat), Ke, 0.0)
    return K


# --------------------------------------------------------------------------- eigen
def frequencies_hz(M, G, K, speed_rpm: float) -> np.ndarray:
    """Sorted non-negative natural frequencies [Hz] of M q'' + Omega G q' + K q = 0.

    Omega = speed_rpm * 2 pi / 60 [rad/s]; M symmetric positive definite, K symmetric
    positive semi-definite, G skew. Standstill: the symmetric generalised problem
    K x = w^2 M x (scipy.linalg.eigh). Spinning: with M = L L^T, y = L^T q,
    Kh = L^-1 K L^-T, Gh = L^-1 G L^-T and z = [Kh^(1/2) y, y'] the equations become
    z' = S z with the real skew-symmetric S = [[0, Kh^(1/2)], [-Kh^(1/2), -Omega Gh]],
    whose eigenvalues are exactly imaginary, +-i w; w are the eigenvalues of the
    Hermitian matrix i S (scipy.linalg.eigvalsh), so no spurious real parts arise.
    Returns n = M.shape[0] frequencies (rigid-body modes ~ 0).
    """
    import scipy.linalg as sla
    Om = speed_rpm * 2.0 * np.pi / 60.0
    n = M.shape[0]
    if Om == 0.0:
        w2 = sla.eigh(K, M, eigvals_only=True)
        return np.sort(np.sqrt(np.clip(w2, 0.0, None))) / (2.0 * np.pi)
    L = sla.cholesky(M, lower=True)
    Li = sla.solve_triangular(L, np.eye(n), lower=True)
    Kh = Li @ K @ Li.T
    Kh = 0.5 * (Kh + Kh.T)
    Gh = Li @ G @ Li.T
    Gh = 0.5 * (Gh - Gh.T)
    ev, Q = sla.eigh(Kh)
    Ks = (Q * np.sqrt(np.clip(ev, 0.0, None))) @ Q.T
    S = np.block([[np.zeros((n, n)), Ks], [-Ks, -Om * Gh]])
    w = sla.eigvalsh(1j * S)
    return np.sort(np.abs(np.sort(w)[n:])) / (2.0 * np.pi)
