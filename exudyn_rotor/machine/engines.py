"""Start-up engines of the machine coupled to the rotor (NumPy and Exudyn): :func:`run_start`
dispatches to ``numpy`` (:mod:`.core`), ``exudyn`` (:mod:`.exudyn_engine`) and
``exudyn-linear`` (:mod:`.exudyn_linear`); the shared pieces are re-exported from
:mod:`.core` (see its docstring for the time stepping and why a PreStep function)."""
from __future__ import annotations

from ..model.errors import InputError
from ..model.schema import RotorModel
from .core import (  # noqa: F401 - the public API of the start engines
    Drive,
    ENGINES,
    StartResult,
    StartSpec,
    Stepper,
    Structure,
    armature_weights,
    finish_result,
    initial_displacement,
    load_from_model,
    machine_from_model,
    progress_bar,
    run_numpy,
    spin_roundoff_tolerance,
    structure_from_model,
)
from .exudyn_engine import run_exudyn
from .exudyn_linear import run_exudyn_linear
from .load import Load


def run_start(model: RotorModel, drive: Drive, spec: StartSpec, engine: str = "numpy",
              progress: bool = True, system=None, load: Load | None = ..., **kw) -> StartResult:
    """Start ``model`` with ``drive``. Engines (:data:`ENGINES`): ``numpy`` (reference,
    a dense LU per step by default, or the exact decoupled step with ``method='spectral'``), ``exudyn`` (the full multibody model of ``build_exudyn``: bodies turn;
    ``bars="per-bar"`` for 124 bar connectors instead of one summed connector per ring), ``exudyn-linear`` (the same linear matrices as ``numpy`` in one sparse
    Exudyn generic ODE2 object; the fast path). ``load``: default = the model's
    ``[motor.load]``; None = no load. ``q0=`` (numpy, exudyn): an initial displacement in
    paper coordinates (:func:`~.core.initial_displacement`), e.g. a lateral deflection."""
    ld = load_from_model(model) if load is ... else load
    if engine == "numpy":
        st = structure_from_model(model, system=system, load=ld)
        return run_numpy(st, drive, spec, progress=progress, **kw)
    if engine == "exudyn":
        return run_exudyn(model, drive, spec, load=ld, progress=progress, system=system, **kw)
    if engine == "exudyn-linear":
        if kw.get("q0") is not None:
            raise ValueError("engine 'exudyn-linear' starts undeformed (q0 is for 'numpy' and 'exudyn')")
        kw.pop("q0", None)
        st = structure_from_model(model, system=system, load=ld)
        return run_exudyn_linear(st, drive, spec, progress=progress, **kw)
    raise InputError(model.source, "engine", f"is {engine!r}", " or ".join(ENGINES))
