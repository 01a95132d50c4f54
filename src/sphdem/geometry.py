"""Plane-wall geometry shared by the water's wall guard (sph/) and the grains' wall contacts (dem/):
one plane projection and one box test, below both; and the simulation domain as one record."""
from collections import namedtuple

from numba import njit

#: the simulation domain: its bounds, which axes are periodic (a periodic axis spans [lo, hi)
#: exactly) and the dimension
Domain = namedtuple("Domain", ["lo", "hi", "periodic", "dim"])


@njit(cache=True, inline="always")
def plane_projection(px, py, pz, point, normal):
    """(gap, c): the signed distance of p in front of the plane through `point` with the unit
    `normal` (< 0 behind it), and the foot c = p - gap n of p on the plane."""
    gap = (px - point[0]) * normal[0] + (py - point[1]) * normal[1] + (pz - point[2]) * normal[2]
    return gap, px - gap * normal[0], py - gap * normal[1], pz - gap * normal[2]


@njit(cache=True, inline="always")
def inside_box(cx, cy, cz, lo, hi, margin=0.0):
    """Whether c lies in the box [lo, hi] (a limited wall's extent), narrowed by `margin` on
    every side (infinite limits stay infinite)."""
    return (lo[0] + margin <= cx <= hi[0] - margin and lo[1] + margin <= cy <= hi[1] - margin
            and lo[2] + margin <= cz <= hi[2] - margin)
