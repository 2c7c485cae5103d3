"""The handles of a built Exudyn rotor (:class:`ExudynRotor`): coordinates, sensors in
paper coordinates, run-time changes of the spin."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.schema import DOF_NAMES, RotorModel
from ..assembly.system import RotorSystem
from . import mapping


@dataclass
class ExudynRotor:
    """The assembled Exudyn rotor and named handles to everything in it.

    Attributes (all Exudyn indices are the ones returned by ``mbs.Add...``):

    SC, mbs            Exudyn SystemContainer and MainSystem, assembled
    model, system      the RotorModel and its NumPy RotorSystem (reference matrices)
    speed_rpm, omega   spin speed the model was built at [rpm], [rad/s]
    nodes              {paper node: NodeRigidBodyRxyz index}
    node_markers       {paper node: MarkerNodeRigid index} (for loads and sensors)
    shaft_object       the shaft's ObjectGenericODE2 index
    shaft_nodes        paper nodes of the shaft object (1..N), in its coordinate order
    armature_bodies    {paper node: ObjectRigidBody index}
    disk_bodies        {paper node: [ObjectRigidBody index, ...]}
    ring_bodies        {paper node: ObjectRigidBody index}
    ring_nodes         {"left"/"right": paper node}
    bearings           {bearing name: RigidBodySpringDamper index}
    bearing_rotational_damping  {bearing name: one-node ObjectGenericODE2 index} for
                       bearings whose C has rotational entries (acting on tilt rates)
    couplings          {(node_i, node_j): RigidBodySpringDamper index} (armature, eq. 8)
    bar_connectors     {(side, bar index 1-based): RigidBodySpringDamper index} (per-bar form)
    bar_markers        {(side, index): (marker on packet body, marker on ring body)}
    bar_form           "per-bar" (one connector per bar) or "ring" (one 6x6 per ring)
    ring_connectors    {side: RigidBodySpringDamper index} (ring form: the summed bars)
    axis_connectors    [(node of marker 0, node of marker 1, K6, C6)] of the connectors whose
                       moment about the rotor axis is a torque between two bodies (armature
                       couplings, ring connectors; K6, C6 in paper node order u v w phi theta psi)
    ring_markers       {side: (marker on packet body, marker on ring body)} (ring form)
    ground, ground_markers  ObjectGround index; {paper node: ground MarkerBodyRigid}
    extra_object       ObjectGenericODE2 over all nodes with the model's external and
                       internal damping and the user's extras (None if there are none)
    extra_damping_ex, extra_stiffness_ex, K_circ_ex   its matrices (Exudyn coordinates);
                       its stiffness is extra_stiffness_ex + omega K_circ_ex
    T                  (n_dof x nODE2) with q_paper = T @ q_exudyn
    ode2_index         {paper node: first global ODE2 index of its node}
    G_shaft_ex         the shaft's unit-spin gyroscopic matrix in Exudyn coordinates
    K_shaft_ex, M_shaft_ex  the shaft's stiffness and mass matrices in Exudyn coordinates
    K_acc_shaft_ex     the shaft's angular-acceleration stiffness (ROSS Kst, Exudyn coords)
    D_shaft_extra_ex   constant extra shaft damping (Exudyn coords) added to Omega*G
    """

    SC: object
    mbs: object
    model: RotorModel
    system: RotorSystem
    speed_rpm: float
    omega: float
    nodes: dict = field(default_factory=dict)
    node_markers: dict = field(default_factory=dict)
    shaft_object: int = -1
    shaft_nodes: list = field(default_factory=list)
    armature_bodies: dict = field(default_factory=dict)
    disk_bodies: dict = field(default_factory=dict)
    ring_bodies: dict = field(default_factory=dict)
    ring_nodes: dict = field(default_factory=dict)
    bearings: dict = field(default_factory=dict)
    bearing_rotational_damping: dict = field(default_factory=dict)
    couplings: dict = field(default_factory=dict)
    bar_connectors: dict = field(default_factory=dict)
    bar_markers: dict = field(default_factory=dict)
    bar_form: str = "per-bar"
    ring_connectors: dict = field(default_factory=dict)
    axis_connectors: list = field(default_factory=list)
    ring_markers: dict = field(default_factory=dict)
    ground: int = -1
    ground_markers: dict = field(default_factory=dict)
    extra_object: int | None = None
    extra_damping_ex: np.ndarray | None = None
    extra_stiffness_ex: np.ndarray | None = None
    K_circ_ex: np.ndarray | None = None
    _state_sensors: dict = field(default_factory=dict, repr=False)
    _paper_sensors: dict = field(default_factory=dict, repr=False)
    T: np.ndarray | None = None
    ode2_index: dict = field(default_factory=dict)
    G_shaft_ex: np.ndarray | None = None
    D_shaft_extra_ex: np.ndarray | None = None
    K_shaft_ex: np.ndarray | None = None
    M_shaft_ex: np.ndarray | None = None
    K_acc_shaft_ex: np.ndarray | None = None

    # ---- coordinates ----------------------------------------------------------
    @property
    def n_ode2(self) -> int:
        return self.T.shape[1]

    def to_paper(self, q_exudyn) -> np.ndarray:
        """Exudyn ODE2 vector(s) (nODE2 or nODE2 x k) in paper coordinates (eq. 16 order)."""
        return self.T @ np.asarray(q_exudyn)

    def to_exudyn(self, q_paper) -> np.ndarray:
        """Paper-ordered vector(s) in Exudyn ODE2 coordinates (T is a permutation)."""
        return self.T.T @ np.asarray(q_paper)

    def matrix_to_paper(self, A_ex) -> np.ndarray:
        """An nODE2 x nODE2 Exudyn matrix (e.g. from ComputeLinearizedSystem) in paper order."""
        return self.T @ np.asarray(A_ex) @ self.T.T

    def paper_permutation(self) -> np.ndarray:
        """Index array p with q_paper = q_exudyn[p] (T is a permutation)."""
        perm = np.argmax(self.T, axis=1)
        if not np.array_equal(self.T[np.arange(len(perm)), perm], np.ones(len(perm))):
            raise ValueError("T is not a permutation (call finalize_mapping after Assemble)")
        return perm

    def spin_column_paper(self) -> np.ndarray:
        """Paper-ordered unit vector of a rigid spin: 1 on every node's phi."""
        e = np.zeros(self.T.shape[0])
        e[3::6] = 1.0
        return e

    def set_initial_state(self, q_paper=None, v_paper=None) -> None:
        """Set the initial ODE2 coordinates and velocities from paper-ordered vectors.

        q_paper [m, rad] and v_paper [m/s, rad/s] are perturbations of the reference
        spinning state: the spin rate ``self.omega`` is added to every node's angle rate c'.
        """
        import exudyn as exu
        n = self.T.shape[0]
        q = np.zeros(n) if q_paper is None else np.asarray(q_paper, float)
        v = np.zeros(n) if v_paper is None else np.asarray(v_paper, float)
        v = v + self.omega * self.spin_column_paper()
        sd = self.mbs.systemData
        sd.SetODE2Coordinates(list(self.to_exudyn(q)), configuration=exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates_t(list(self.to_exudyn(v)), configuration=exu.ConfigurationType.Initial)

    def perturbation_to_paper(self, q_exudyn, t) -> np.ndarray:
        """Paper coordinates of an Exudyn state at time t [s], rigid spin angle removed.

        q_exudyn: (nODE2,) or (k, nODE2) rows for times t (k,). Only valid for a
        constant spin ``self.omega`` started at angle 0.
        """
        Q = np.atleast_2d(np.asarray(q_exudyn, float))
        tt = np.atleast_1d(np.asarray(t, float))
        P = Q @ self.T.T - np.outer(self.omega * tt, self.spin_column_paper())
        return P[0] if np.ndim(q_exudyn) == 1 else P

    # ---- sensors ------------------------------------------------------------------
    def add_state_sensors(self) -> dict:
        """Add (once) internal-storage sensors of all coordinates and velocities.

        Two ``SensorBody`` on the shaft's GenericODE2 (all its coordinates) and two
        ``SensorNode`` per non-shaft node (rings). Returns {"shaft" or paper node:
        (coordinate sensor, velocity sensor)}; read the stored histories after a
        simulation with :meth:`sensor_states`. Call before ``mbs.Assemble()``.
        """
        import exudyn as exu
        import exudyn.itemInterface as ii
        if self._state_sensors:
            return self._state_sensors
        ovs = (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
        out = {"shaft": tuple(self.mbs.AddSensor(ii.SensorBody(
            bodyNumber=self.shaft_object, storeInternal=True, writeToFile=False,
            outputVariableType=ov)) for ov in ovs)}
        for nd, n in self.nodes.items():
            if nd in self.shaft_nodes:
                continue
            out[nd] = tuple(self.mbs.AddSensor(ii.SensorNode(
                nodeNumber=n, storeInternal=True, writeToFile=False, outputVariableType=ov))
                for ov in ovs)
        self._state_sensors = out
        return out

    def sensor_states(self, remove_spin: bool = True):
        """(t [s], Q, V): stored histories in paper order (k x n_dof each).

        With ``remove_spin`` the reference rigid spin (angle omega t, rate omega) is
        subtracted from every node's phi, giving the perturbation of eq. 17.
        """
        sens = self._state_sensors
        n = self.T.shape[0]
        dq = np.asarray(self.mbs.GetSensorStoredData(sens["shaft"][0]))
        dv = np.asarray(self.mbs.GetSensorStoredData(sens["shaft"][1]))
        t = dq[:, 0]
        Q = np.zeros((len(t), n)); V = np.zeros((len(t), n))
        perm = np.array(mapping.PAPER_FROM_EX)
        for j, nd in enumerate(self.shaft_nodes):
            o = 6 * (nd - 1)
            Q[:, o:o + 6] = dq[:, 1 + 6 * j + perm]
            V[:, o:o + 6] = dv[:, 1 + 6 * j + perm]
        for nd, (sq, sv) in sens.items():
            if nd == "shaft":
                continue
            o = 6 * (nd - 1)
            Q[:, o:o + 6] = np.asarray(self.mbs.GetSensorStoredData(sq))[:, 1 + perm]
            V[:, o:o + 6] = np.asarray(self.mbs.GetSensorStoredData(sv))[:, 1 + perm]
        if remove_spin:
            e = self.spin_column_paper()
            Q = Q - np.outer(self.omega * t, e)
            V = V - self.omega * e[None, :]
        return t, Q, V

    # ---- run-time changes -----------------------------------------------------
    def set_spin_speed(self, omega: float, omega_dot: float | None = None) -> None:
        """Update the shaft's gyroscopic term to omega [rad/s] (e.g. in a PreStep function).

        The shaft GenericODE2's damping matrix becomes omega G (+ extra shaft damping) and,
        with internal damping, the extras' stiffness K_extra + omega K_circ; the rigid
        bodies' gyroscopic terms follow the nodes' actual angular velocities by themselves.
        With ``omega_dot`` [rad/s^2] the shaft's stiffness becomes K + omega_dot K_acc
        (the angular-acceleration term, ROSS ``Kst``); None leaves it unchanged.
        """
        D = omega * self.G_shaft_ex
        if self.D_shaft_extra_ex is not None:
            D = D + self.D_shaft_extra_ex
        self.mbs.SetObjectParameter(self.shaft_object, "dampingMatrix", D)
        if omega_dot is not None and self.K_acc_shaft_ex is not None:
            self.mbs.SetObjectParameter(self.shaft_object, "stiffnessMatrix",
                                        self.K_shaft_ex + float(omega_dot) * self.K_acc_shaft_ex)
        if self.extra_object is not None and np.any(self.K_circ_ex):
            self.mbs.SetObjectParameter(self.extra_object, "stiffnessMatrix",
                                        self.extra_stiffness_ex + omega * self.K_circ_ex)
        self.omega = float(omega)

    # ---- sensors in paper coordinates -------------------------------------------
    def add_paper_sensor(self, node: int, velocity: bool = False) -> int:
        """A ``SensorNode`` (internal storage) of all six coordinates (or their rates) of
        paper node ``node``; read it with :meth:`paper_sensor_data`. Before Assemble."""
        import exudyn as exu
        import exudyn.itemInterface as ii
        if node not in self.nodes:
            raise ValueError(f"node {node} is not a paper node (1..{len(self.nodes)})")
        ov = exu.OutputVariableType.Coordinates_t if velocity else exu.OutputVariableType.Coordinates
        s = self.mbs.AddSensor(ii.SensorNode(nodeNumber=self.nodes[node], storeInternal=True,
                                             writeToFile=False, outputVariableType=ov))
        self._paper_sensors[s] = (int(node), bool(velocity))
        return s

    def paper_sensor_data(self, sensor: int, node: int | None = None, remove_spin: bool = True):
        """(t [s], {dof name: history}) of a sensor in paper coordinates.

        ``sensor``: from :meth:`add_paper_sensor` (six coordinates ``u v w phi theta psi``
        [m, rad] or their rates), or any SensorNode/SensorMarker/SensorBody whose output is
        a 3-vector in Exudyn axes (Displacement, Position, Velocity, Force, ...; then
        ``node`` may be given for the record and the names are ``x y z`` of the paper
        frame: axial, lateral y, lateral z). ``remove_spin``: subtract the reference spin
        angle omega t (or rate omega) from phi, giving the torsion of eq. 17.
        """
        d = np.asarray(self.mbs.GetSensorStoredData(sensor), float)
        t = d[:, 0]
        vals = d[:, 1:]
        if sensor in self._paper_sensors:
            nd, vel = self._paper_sensors[sensor]
            P = vals[:, list(mapping.PAPER_FROM_EX)]
            out = {name: P[:, k].copy() for k, name in enumerate(DOF_NAMES)}
            if remove_spin:
                out["phi"] = out["phi"] - (self.omega if vel else self.omega * t)
            return t, out
        if vals.shape[1] != 3:
            raise ValueError(f"sensor {sensor}: {vals.shape[1]} values; expected a 3-vector output "
                             "or a sensor from add_paper_sensor")
        P = vals @ mapping.A          # paper = A^T exudyn, row-wise: E @ A
        return t, {"x": P[:, 0], "y": P[:, 1], "z": P[:, 2]}
