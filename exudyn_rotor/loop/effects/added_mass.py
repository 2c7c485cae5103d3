"""``added_mass``: a rigid point mass with inertia at one node (coupling hub, fan, key).

Parts mounted for the test or in service (coupling half, fan, balancing weights,
sensors' brackets) add mass and rotary inertia. The effect adds a
:class:`~exudyn_rotor.model.schema.Disk` at ``node`` with mass ``mass``, polar inertia
``mass * gyration_radius**2`` and diametral inertia half the polar one (thin disk).
Writing the inertia through a radius of gyration keeps the part physical: no inertia
without mass, no part larger than the rotor.

Discrete choice (scanned): the shaft node. Parameters: ``mass`` [kg], fitted linearly in
units of 1 kg, bounds 0 .. 1000; ``gyration_radius`` [m] (polar), linearly in units of
0.1 m, bounds 0 .. 0.5.
"""
from __future__ import annotations

from ...model.schema import Disk
from .base import Effect, Param, register


@register
class AddedMass(Effect):
    name = "added_mass"
    description = "point mass with polar inertia m r_g^2 (diametral = polar/2) at one shaft node"
    parametric = True

    def features(self, model, values, choice, p):
        return [values["mass"], values["mass"] * values["gyration_radius"] ** 2]

    def choices(self, model):
        return [{"node": n} for n in range(1, model.n_shaft_nodes + 1)]

    def params(self, model, choice=None):
        return [Param("mass", "kg", 0.0, 0.0, 1000.0, log=False, scale=1.0, prior_std=100.0,
                      description="added mass"),
                Param("gyration_radius", "m", 0.0, 0.0, 0.5, log=False, scale=0.1,
                      prior_std=3.0, description="polar radius of gyration of the added part")]

    def start_values(self, model, choice):
        return {"mass": 0.5, "gyration_radius": 0.05}

    def describe_choice(self, choice):
        return f"node {choice.get('node')}"

    def _modify(self, model, values, choice):
        ip = values["mass"] * values["gyration_radius"] ** 2
        model.disks.append(Disk(node=int(choice["node"]), mass=values["mass"],
                                polar_inertia=ip, diametral_inertia=0.5 * ip,
                                name="added_mass"))
