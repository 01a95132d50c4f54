"""Pair loops compiled once for each set of model choices they meet.

A loop that reads its model choices (sph/params.MODEL_FIELDS) from the record at run time tests
each of them at every pair, and its open axes test the minimum image at every pair too: on the
2D dam break of `sphdem bench sph` these tests took a third of the fluid's rates
(docs/performance.md, session 18). A loop written as `make(models, periodic)`, with `models`
the record's model fields and `periodic` the box's periodic axes, takes them as constants
(with_models, with_open_axes), so that the compiler drops every branch of the other models.
`Specialised(make)` is the loop that a backend names: it compiles `make` for the choices of each
call's record and box the first time it meets them, and Numba caches each compiled loop on disk
under its own key (the closure's values are part of it).
"""
import functools

from numba import njit

from .params import NUMBER_FIELDS, SphParams


@njit(cache=True, inline="always")
def with_models(prm, models):
    """The record `prm` with its model fields replaced by `models` (a closure's constants)."""
    return SphParams(*(prm[:NUMBER_FIELDS] + models))


@njit(cache=True, inline="always")
def with_open_axes(box, periodic):
    """The box lengths as a tuple, a constant 0 along the axes that `periodic` leaves open (so
    that neighbors.minimum_image's test falls away there)."""
    return (box[0] if periodic[0] else 0.0, box[1] if periodic[1] else 0.0,
            box[2] if periodic[2] else 0.0)


class Specialised:
    """The loop `make(models, periodic)(fluid, pairs, box, prm, *rest)`, compiled once per set
    of model choices of `prm` and periodic axes of `box`."""

    def __init__(self, make):
        self.make = make
        self.loops = {}
        functools.update_wrapper(self, make)

    def __call__(self, fluid, pairs, box, prm, *rest):
        key = (tuple(prm[NUMBER_FIELDS:]), tuple(bool(length > 0.0) for length in box))
        loop = self.loops.get(key)
        if loop is None:
            loop = self.loops[key] = self.make(*key)
        return loop(fluid, pairs, box, prm, *rest)
