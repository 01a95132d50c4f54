"""coupling.model -> the class of the coupling: the one place that knows every model."""
from .averaged import AveragedCoupling
from .coupler import Coupling

#: coupling.model -> its coupling (the schema's Literal lists the same names; a test holds them
#: equal)
COUPLING_MODELS = {"paper": Coupling, "averaged": AveragedCoupling}


def coupling_model(name: str):
    try:
        return COUPLING_MODELS[name]
    except KeyError:
        raise ValueError(f"coupling.model = {name!r}: one of {', '.join(COUPLING_MODELS)}") \
            from None
