"""sphdem: a WCSPH-DEM simulator of hydraulic soil erosion.

    import sphdem
    case = sphdem.load_case("dam-break", ["sph.dx=0.02"])
    summary = sphdem.run_case(case, "runs/dam-break")
"""
from .case.schema import Case, CaseError, builtin_case_names, load_case
from .runner import run_case
from .simulation import Simulation
from .step import InstabilityError
from .version import VERSION as __version__

__all__ = ["Case", "CaseError", "InstabilityError", "Simulation", "builtin_case_names",
           "load_case", "run_case"]
