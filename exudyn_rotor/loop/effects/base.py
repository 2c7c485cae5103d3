"""Base classes and the registry of the effect library (see the package docstring)."""
from __future__ import annotations

import pickle
from dataclasses import dataclass

import numpy as np

from ...model.schema import RotorModel


def fast_copy(model: RotorModel) -> RotorModel:
    """A deep copy of ``model`` (via pickle, several times faster than copy.deepcopy)."""
    return pickle.loads(pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL))


@dataclass(frozen=True)
class Param:
    """One continuous parameter of an effect (or of the base tuning).

    name: short identifier; unit: its SI unit; nominal: the value meaning "as in the
    model" (1 for a scale, 0 for an added amount); log: fitted as ln(value) (then
    ``scale`` is unused) or linearly as value/scale; lower/upper: physical bounds;
    prior_std: standard deviation of the Tikhonov prior toward the nominal, in the
    fitted coordinate theta (ln-units for log parameters, units of ``scale`` otherwise).
    """

    name: str
    unit: str
    nominal: float
    lower: float
    upper: float
    log: bool = True
    scale: float = 1.0
    prior_std: float = 1.0
    description: str = ""

    def to_theta(self, value: float) -> float:
        return float(np.log(value)) if self.log else float(value) / self.scale

    def from_theta(self, theta: float) -> float:
        return float(np.exp(theta)) if self.log else float(theta) * self.scale

    @property
    def theta_nominal(self) -> float:
        return self.to_theta(self.nominal)

    @property
    def theta_bounds(self) -> tuple[float, float]:
        return self.to_theta(self.lower), self.to_theta(self.upper)


class Effect:
    """Base class of a library effect.

    Subclasses set ``name`` and ``description`` and implement :meth:`params` and
    :meth:`_modify` (which changes the already-copied model in place). ``choices``
    returns the discrete alternatives (a list of dicts; ``[{}]`` when there are none).
    """

    name: str = ""
    description: str = ""

    def params(self, model: RotorModel, choice: dict) -> list[Param]:
        raise NotImplementedError

    def choices(self, model: RotorModel) -> list[dict]:
        return [{}]

    #: True when :meth:`features` describes the effect exactly (see there)
    parametric: bool = False

    def features(self, model: RotorModel, values: dict, choice: dict, p) -> list[float]:
        """Scalar features of this effect's values (and of the tuning p) in which the
        model's M, G and K are linear: M(theta) = sum_k phi_k(theta) A_k (issue 10.4). The
        fit builds the A_k once from a few exact assemblies and checks the decomposition
        at an extra point; an effect without features (``parametric = False``) is
        evaluated through model copies."""
        return []

    def speed_offset(self, values: dict) -> float:
        """Spin speed this effect adds [rpm] (only ``spin_speed``)."""
        return 0.0

    def refine_choices(self, model: RotorModel, choice: dict) -> list[dict]:
        """Neighbouring discrete choices of ``choice`` for a local search after the
        screening (e.g. the next bar position); default none."""
        return []

    def same_place(self, model: RotorModel, a: dict, b: dict) -> bool:
        """True when two discrete choices are the same explanation within the resolution
        the effect claims (e.g. bar groups a bar apart); default: equal choices."""
        return a == b

    def start_values(self, model: RotorModel, choice: dict) -> dict:
        """Starting values of the fit (name -> value); default: the nominal values."""
        return {p.name: p.nominal for p in self.params(model, choice)}

    def applicable(self, model: RotorModel) -> bool:
        """False when the model lacks the parts this effect acts on."""
        return True

    def apply(self, model: RotorModel, values: dict, choice: dict | None = None,
              copy: bool = True) -> RotorModel:
        """A modified copy of ``model`` with this effect at ``values`` (name -> value).

        ``copy=False`` modifies ``model`` itself (only for a model that is already a
        private copy, e.g. inside a fit).
        """
        choice = dict(choice or {})
        out = fast_copy(model) if copy else model
        full = {p.name: float(values.get(p.name, p.nominal)) for p in self.params(model, choice)}
        self._modify(out, full, choice)
        out.applied_effects.append({"name": self.name, "choice": choice, "values": full})
        return out

    def _modify(self, model: RotorModel, values: dict, choice: dict) -> None:
        raise NotImplementedError

    def describe_choice(self, choice: dict) -> str:
        return ", ".join(f"{k}={v}" for k, v in choice.items()) or "-"


class BaseTuning(Effect):
    """The paper's tuning parameters p = [p1, p2, p3] (eqs 19-21), always fitted.

    p1 = k_T1/k_T1,0 and p2 = k_T2/k_T2,0 scale the armature torsion couplings, p3 = l/l0
    the end-bar length (bar stiffnesses k0/p3^n). Fitted as ln(p) with a prior of one
    e-fold around the model's own p.
    """

    name = "base_tuning"
    description = "paper tuning parameters p1, p2, p3 (eqs 19-21)"
    parametric = True

    def features(self, model, values, choice, p):
        # armature torsion couplings linear in p1, p2; bar stiffnesses k0 / p3^n, n = 1, 2, 3
        p3 = values["p3"]
        return [values["p1"], values["p2"], 1.0 / p3, p3 ** -2, p3 ** -3]

    def params(self, model, choice=None):
        p = np.asarray(model.p, float)
        return [Param("p1", "-", float(p[0]), p[0] * 1e-3, p[0] * 1e3, prior_std=1.0,
                      description="k_T1 / k_T1,0 (outer armature torsion couplings)"),
                Param("p2", "-", float(p[1]), p[1] * 1e-3, p[1] * 1e3, prior_std=1.0,
                      description="k_T2 / k_T2,0 (inner armature torsion couplings)"),
                Param("p3", "-", float(p[2]), p[2] * 0.1, p[2] * 10.0, prior_std=1.0,
                      description="l / l0, end-bar length ratio (eq. 21)")]

    def _modify(self, model, values, choice):
        model.p = np.array([values["p1"], values["p2"], values["p3"]], float)

    def apply(self, model, values, choice=None):
        # the base tuning is the model's own parameter, not an added effect: no record
        out = fast_copy(model)
        full = {p.name: float(values.get(p.name, p.nominal)) for p in self.params(model)}
        self._modify(out, full, {})
        return out


EFFECTS: dict[str, type[Effect]] = {}


def register(cls: type[Effect]) -> type[Effect]:
    """Class decorator: add an effect class to :data:`EFFECTS` under ``cls.name``."""
    if not cls.name:
        raise ValueError(f"{cls.__name__} has no name")
    EFFECTS[cls.name] = cls
    return cls


def get_effect(name: str) -> Effect:
    """An instance of the library effect ``name`` (KeyError lists the known names)."""
    try:
        return EFFECTS[name]()
    except KeyError:
        raise KeyError(f"unknown effect {name!r}; library: {', '.join(EFFECTS)}") from None


# the library (import order = default order of the candidates)
