"""Backends: the loops that run the laws, behind one interface (backends/cpu.py documents it).

`step.py`, `dem/system.py` and `coupling/coupler.py` call `backend.NAME(...)` on the backend
that `run.backend` names; a second backend (numba-cuda kernels, one thread per particle)
implements the same names and reuses every scalar law."""
from importlib import import_module

#: run.backend -> the module that implements the interface
BACKENDS = {"cpu": "sphdem.backends.cpu"}


def backend(name: str):
    """The module of run.backend = name."""
    try:
        return import_module(BACKENDS[name])
    except KeyError:
        raise ValueError(f"run.backend = {name!r}: one of {', '.join(BACKENDS)}") from None
