"""Backends: the loops that run the laws, behind one interface (backends/cpu.py documents it).

`step.py`, `dem/system.py` and `coupling/coupler.py` call `backend.NAME(...)` on the backend
that `run.backend` names; a second backend (backends/cuda.py: numba-cuda kernels, one thread
per particle) implements the same names and reuses every scalar law and particle body. Each
backend says which phases of a step it runs (PHASES), and may name options it does not run yet
(`refusals(case)`); a case that needs another phase or such an option is refused."""
from importlib import import_module

from ..errors import CaseError

#: run.backend -> the module that implements the interface
BACKENDS = {"cpu": "sphdem.backends.cpu", "cuda": "sphdem.backends.cuda"}


def backend(name: str):
    """The module of run.backend = name."""
    try:
        return import_module(BACKENDS[name])
    except KeyError:
        raise ValueError(f"run.backend = {name!r}: one of {', '.join(BACKENDS)}") from None


def phases_of(case) -> set:
    """The phases a case's steps need: fluid, grains, coupling."""
    needed = set()
    if case.has_fluid:
        needed.add("fluid")
    if case.has_grains:
        needed.add("grains")
    if case.is_coupled:
        needed.add("coupling")
    return needed


def backend_for(case, stepper=None):
    """The module of the case's run.backend, which must run every phase the case needs, and
    every option it uses (`stepper`: the grain system's, dem/substeps.py, where one is built)."""
    module = backend(case.run.backend)
    if hasattr(module, "check_ready"):
        module.check_ready()  # a GPU backend without a GPU says what to do
    missing = phases_of(case) - module.PHASES
    if missing:
        raise CaseError(f"run.backend = {case.run.backend!r} does not run the "
                        f"{' and '.join(sorted(missing))} of this case yet (it runs the "
                        f"{' and '.join(sorted(module.PHASES))}): set run.backend = 'cpu'")
    refused = module.refusals(case, stepper) if hasattr(module, "refusals") else []
    if refused:
        raise CaseError(f"run.backend = {case.run.backend!r}: " + "; ".join(refused)
                        + ": set run.backend = 'cpu', or the key to its default")
    return module
