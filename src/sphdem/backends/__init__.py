"""Backends: the loops that run the laws, behind one interface (backends/cpu.py documents it).

`step.py`, `dem/system.py` and `coupling/coupler.py` call `backend.NAME(...)` on the backend
that `run.backend` names; a second backend (backends/cuda.py: numba-cuda kernels, one thread
per particle) implements the same names and reuses every scalar law and particle body. Each
backend says which phases of a step it runs (PHASES), and may name options it does not run yet
(`refusals(case)`); a case that needs another phase or such an option is refused."""
import sys
from importlib import import_module

from ..errors import CaseError

#: (backend, phase) pairs already noted on stderr as run on the host (once per process)
_NOTED = set()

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


def backend_for(case):
    """The module of the case's run.backend, which must run every phase the case needs, and
    every option it uses (`refusals`)."""
    module = backend(case.run.backend)
    if hasattr(module, "check_ready"):
        module.check_ready()  # a GPU backend without a GPU says what to do
    missing = phases_of(case) - module.PHASES
    if missing:
        raise CaseError(f"run.backend = {case.run.backend!r} does not run the "
                        f"{' and '.join(sorted(missing))} of this case yet (it runs the "
                        f"{' and '.join(sorted(module.PHASES))}): set run.backend = 'cpu'")
    refused = module.refusals(case) if hasattr(module, "refusals") else []
    if refused:
        raise CaseError(f"run.backend = {case.run.backend!r}: " + "; ".join(refused)
                        + ": set run.backend = 'cpu', or the key to its default")
    for phase in host_phases(module, case):
        if (case.run.backend, phase) not in _NOTED:
            _NOTED.add((case.run.backend, phase))
            print(f"note: run.backend = {case.run.backend!r} runs the {phase}'s loops on the "
                  "host (they have no kernels yet): every fluid step copies the state to the "
                  "host and back", file=sys.stderr)
    return module


def host_phases(module, case) -> list:
    """The phases of the case that the backend runs on the host (its HOST_PHASES), sorted."""
    return sorted(phases_of(case) & set(getattr(module, "HOST_PHASES", ())))


def loops_for(module, phase: str):
    """The loops that `phase` (fluid, grains, coupling) calls: the backend's own, or, for a
    phase that it runs on the host (HOST_PHASES), its host view (`HOST_VIEW`: the CPU
    backend's loops, each run once the state is back on the host)."""
    if phase in getattr(module, "HOST_PHASES", ()):
        return module.HOST_VIEW
    return module
