"""The opening of a kernel pair loop over a neighbour table, written once: the separation of a
pair under the minimum image, its squared length and the kernel (its value or its gradient
factor) at that distance. The fluid's, the coupling's and the gauges' table loops call these
(docs/architecture.md names the two loops that do not); a GPU backend's device loops can call
the same. `prm` is any record with h, kernel_id and alpha_d (sph/params.SphParams,
coupling/params.CouplingParams).
"""
import math

from numba import njit

from ..neighbors import separation
from .kernels import kernel_gradient_factor, kernel_value


@njit(cache=True, inline="always")
def pair_gradient(pos_a, a, pos_b, b, box, prm):
    """r = x_a - x_b (minimum image), |r|^2, and F_ab = (1/r) dW/dr (sph/kernels.py), so that
    grad_a W_ab = F_ab r; F_ab = 0 beyond the support 2h."""
    rx, ry, rz = separation(pos_a, a, pos_b, b, box)
    r2 = rx * rx + ry * ry + rz * rz
    f = kernel_gradient_factor(prm.kernel_id, math.sqrt(r2) / prm.h, prm.alpha_d, prm.h)
    return rx, ry, rz, r2, f


@njit(cache=True, inline="always")
def pair_weight(pos_a, a, pos_b, b, box, prm):
    """r = x_a - x_b (minimum image) and W(|r|) (sph/kernels.py); W = 0 beyond the support 2h."""
    rx, ry, rz = separation(pos_a, a, pos_b, b, box)
    w = kernel_value(prm.kernel_id, math.sqrt(rx * rx + ry * ry + rz * rz) / prm.h, prm.alpha_d)
    return rx, ry, rz, w
