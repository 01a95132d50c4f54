"""Smoothing kernels with compact support 2h.

Each kernel is written as W(q) = alpha_d * w(q), q = r / h, and the drivers use
F(q) = (1/r) dW/dr = alpha_d * w'(q) / (q h^2), which stays finite at r = 0, so that
grad_i W_ij = F * (x_i - x_j) needs no division by the distance.
"""
import math

from numba import njit

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
KERNEL_IDS = {"cubic": CUBIC_SPLINE, "wendland": WENDLAND_C2}

#: support radius in units of h, for both kernels
SUPPORT = 2.0


def kernel_normalisation(kernel_id: int, h: float, dim: int) -> float:
    """alpha_d of the kernel so that its integral over the plane (2D) or space (3D) is 1.

    Cubic spline (paper Eq. 6): 15/(7 pi h^2) in 2D, 3/(2 pi h^3) in 3D.
    Wendland C2 (Wendland 1995, support 2h): 7/(4 pi h^2) in 2D, 21/(16 pi h^3) in 3D.
    """
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    if kernel_id == CUBIC_SPLINE:
        return 15.0 / (7.0 * math.pi * h**2) if dim == 2 else 3.0 / (2.0 * math.pi * h**3)
    if kernel_id == WENDLAND_C2:
        return 7.0 / (4.0 * math.pi * h**2) if dim == 2 else 21.0 / (16.0 * math.pi * h**3)
    raise ValueError(f"unknown kernel id {kernel_id}")


@njit(cache=True, fastmath=False)
def kernel_value(kernel_id, q, alpha_d):
    """W(q) for q = r/h.

    Cubic spline, Eq. 6: alpha_d (2/3 - q^2 + q^3/2) for q < 1, alpha_d/6 (2 - q)^3 for 1 <= q < 2.
    Wendland C2: alpha_d (1 - q/2)^4 (2q + 1) for q < 2.
    """
    if q >= SUPPORT:
        return 0.0
    if kernel_id == CUBIC_SPLINE:
        if q < 1.0:
            return alpha_d * (2.0 / 3.0 - q * q + 0.5 * q * q * q)
        t = 2.0 - q
        return alpha_d / 6.0 * t * t * t
    t = 1.0 - 0.5 * q
    return alpha_d * t * t * t * t * (2.0 * q + 1.0)


@njit(cache=True, fastmath=False)
def kernel_gradient_factor(kernel_id, q, alpha_d, h):
    """F = (1/r) dW/dr, so that grad_i W_ij = F (x_i - x_j).

    Cubic spline: dW/dq = alpha_d (-2q + 3q^2/2) for q < 1, -alpha_d/2 (2 - q)^2 for 1 <= q < 2.
    Wendland C2: dW/dq = -5 alpha_d q (1 - q/2)^3.
    F = dW/dq / (q h^2), written without the division by q where q can be 0.
    """
    if q >= SUPPORT:
        return 0.0
    inv_h2 = 1.0 / (h * h)
    if kernel_id == CUBIC_SPLINE:
        if q < 1.0:
            return alpha_d * (-2.0 + 1.5 * q) * inv_h2
        t = 2.0 - q
        return -0.5 * alpha_d * t * t / q * inv_h2
    t = 1.0 - 0.5 * q
    return -5.0 * alpha_d * t * t * t * inv_h2


#: sub-cells per side of kernel_cell_integral's midpoint rule
CELL_SUBDIVISIONS = 4


@njit(cache=True, inline="always")
def kernel_cell_integral(kernel_id, rx, ry, rz, side, dim, alpha_d, h):
    """The integral of W(x_i - y) over y in the cell (a square in the x-z plane in 2D, a cube in
    3D) of side `side` centred on x_j, with r = x_i - x_j: the midpoint rule on
    CELL_SUBDIVISIONS^dim sub-cells. A lattice particle's share of a support where W V at the
    cell's centre samples the kernel too coarsely: at h = 1.2 dx the three layers of a wall give
    0.215 of the support of a point dx/2 in front of its face, the exact share being 0.2365
    (cubic spline, 2D); this rule gives it to 0.3% (tests/unit/test_kernels.py)."""
    n = CELL_SUBDIVISIONS
    sub = side / n
    n_y = n if dim == 3 else 1
    total = 0.0
    for a in range(n):
        dx = rx + (a + 0.5) * sub - 0.5 * side
        for b in range(n_y):
            dy = ry + ((b + 0.5) * sub - 0.5 * side if dim == 3 else 0.0)
            for c in range(n):
                dz = rz + (c + 0.5) * sub - 0.5 * side
                q = math.sqrt(dx * dx + dy * dy + dz * dz) / h
                total += kernel_value(kernel_id, q, alpha_d)
    return total * sub**dim
