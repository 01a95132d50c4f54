"""The fluid's pair loops compiled once for each set of model choices and periodic axes.

A loop that reads its model choices (sph/params.MODEL_FIELDS) from the record at run time tests
each of them at every pair, and its open axes test the minimum image at every pair too: on the
2D dam break of `sphdem bench sph` these tests took a fifth of the fluid's rates
(docs/performance.md, session 18). `Specialised(make)` is such a loop written as
`make(models, periodic)`, called as `loop(fluid, pairs, box, prm, ...)`: compiled for the
model fields of each call's `prm` and the periodic axes of its `box` (compiled.PerChoice), it
takes them as constants through with_models and neighbors.with_open_axes.
"""
from numba import njit

from ..compiled import PerChoice
from ..neighbors import periodic_axes
from .params import NUMBER_FIELDS, SphParams


@njit(cache=True, inline="always")
def with_models(prm, models):
    """The record `prm` with its model fields replaced by `models` (a closure's constants)."""
    return SphParams(*(prm[:NUMBER_FIELDS] + models))


def model_key(prm, box) -> tuple:
    """prm's model fields and box's periodic axes: the key part of every loop compiled for the
    fluid's model choices (here and in coupling/drivers.py)."""
    return tuple(prm[NUMBER_FIELDS:]), periodic_axes(box)


def models_and_axes(fluid, pairs, box, prm, *rest):
    """The key of a fluid loop: model_key."""
    return model_key(prm, box)


def Specialised(make):
    """The fluid loop `make(models, periodic)`, compiled per models_and_axes."""
    return PerChoice(make, models_and_axes)
