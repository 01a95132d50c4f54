"""Loops compiled once for each set of choices they meet.

A Numba loop that reads a choice at run time (a model, a periodic axis) tests it at every
particle or pair. `PerChoice(make, choices)` is a loop written as `make(*key)`, where `key =
choices(*args)` is a tuple of the choices a call's arguments hold: it compiles `make(*key)` the
first time it meets that key, with the key's values as constants, so that the compiler drops the
branches of the other choices. Numba caches each compiled loop on disk under its own key (a
closure's values are part of its cache index). The loop must take the constants inside its
`prange` body: Numba passes what is set before the parallel loop to its body as run-time
arguments.
"""
import functools


class PerChoice:
    """The loop `make(*choices(*args))(*args)`, compiled once per key."""

    def __init__(self, make, choices):
        self.make = make
        self.choices = choices
        self.loops = {}
        functools.update_wrapper(self, make)

    def __call__(self, *args):
        key = self.choices(*args)
        loop = self.loops.get(key)
        if loop is None:
            loop = self.loops[key] = self.make(*key)
        return loop(*args)
