"""Kernel moments on a lattice, and gradient antisymmetry."""
import numpy as np
import pytest

from sphdem.sph.kernels import (CUBIC_SPLINE, WENDLAND_C2, kernel_gradient_factor, kernel_normalisation,
                                kernel_value)


def lattice(dim, n=6):
    r = np.arange(-n, n + 1, dtype=float)
    grids = np.meshgrid(*([r] * dim), indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel,h_factor", [(CUBIC_SPLINE, 1.2), (CUBIC_SPLINE, 1.3),
                                             (CUBIC_SPLINE, 1.5), (WENDLAND_C2, 1.6),
                                             (WENDLAND_C2, 2.0)])
def test_partition_of_unity_on_lattice(dim, kernel, h_factor):
    """sum_j V_j W_ij = 1 within 0.5% (unit spacing, V_j = 1) at a particle, and at an
    off-lattice point. Wendland C2 needs h >= 1.6 dx for 0.5% (at 1.3 dx it is 1% off,
    see docs/model.md)."""
    h = h_factor
    alpha = kernel_normalisation(kernel, h, dim)
    pts = lattice(dim)
    for shift in (0.0, 0.37):
        q = np.linalg.norm(pts - shift, axis=1) / h
        total = sum(kernel_value(kernel, qq, alpha) for qq in q)
        assert abs(total - 1.0) < 0.005, total


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_kernel_integrates_to_one(dim, kernel):
    """Fine-lattice quadrature of W over its support gives 1 within 0.1%: checks alpha_d."""
    h = 1.0
    step = 0.02 if dim == 2 else 0.05
    r = np.arange(-2.0, 2.0 + step / 2, step)
    grids = np.meshgrid(*([r] * dim), indexing="ij")
    q = np.sqrt(sum(g**2 for g in grids)) / h
    alpha = kernel_normalisation(kernel, h, dim)
    w = np.vectorize(lambda x: kernel_value(kernel, x, alpha))(q)
    assert abs(w.sum() * step**dim - 1.0) < 1e-3


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_gradient_is_derivative_and_antisymmetric(kernel):
    """F = (1/r) dW/dr matches a finite difference of W, and grad_i W_ij = -grad_j W_ji."""
    h = 1.3
    alpha = kernel_normalisation(kernel, h, 2)
    rng = np.random.default_rng(1)
    for _ in range(50):
        xi, xj = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        r = np.linalg.norm(xi - xj)
        f = kernel_gradient_factor(kernel, r / h, alpha, h)
        eps = 1e-6
        fd = (kernel_value(kernel, (r + eps) / h, alpha) - kernel_value(kernel, (r - eps) / h, alpha)) / (2 * eps)
        assert f * r == pytest.approx(fd, rel=1e-5, abs=1e-9)
        grad_ij = f * (xi - xj)
        grad_ji = kernel_gradient_factor(kernel, r / h, alpha, h) * (xj - xi)
        np.testing.assert_allclose(grad_ij, -grad_ji, rtol=0, atol=1e-15)


def test_kernel_vanishes_outside_support():
    for kernel in (CUBIC_SPLINE, WENDLAND_C2):
        assert kernel_value(kernel, 2.0, 1.0) == 0.0
        assert kernel_gradient_factor(kernel, 2.0001, 1.0, 1.0) == 0.0


def half_space_share(kernel, dim, h, gap):
    """Brute force: the integral of W over the half space x < -gap, by a fine midpoint rule
    (spacing h/100 in 2D, h/25 in 3D) over the support."""
    step = h / 100.0 if dim == 2 else h / 25.0
    r = np.arange(-2.0 * h + step / 2, 2.0 * h, step)
    x = -gap - step * (np.arange(int((2.0 * h - gap) / step) + 1) + 0.5)  # cells end on the face
    grids = np.meshgrid(x, *([r] * (dim - 1)), indexing="ij")
    q = np.sqrt(sum(g**2 for g in grids)) / h
    w = np.vectorize(lambda qq: kernel_value(kernel, qq, kernel_normalisation(kernel, h, dim)))(q)
    return float(w.sum() * step**dim)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_cell_integral_gives_a_walls_share_of_the_support(dim, kernel):
    """Three layers of wall cells (spacing dx, h = 1.2 dx) behind a face dx/2 from a point:
    the sum of kernel_cell_integral over them is the brute-force half-space integral within
    1%; the kernel sampled at the cells' centres (W dx^dim) misses it by more than 5% (the
    error the cell integral is there to remove). Over a whole lattice it sums to 1."""
    from sphdem.sph.kernels import kernel_cell_integral

    dx = 1.0
    h = 1.2 * dx
    alpha = kernel_normalisation(kernel, h, dim)
    exact = half_space_share(kernel, dim, h, 0.5 * dx)
    offsets = range(-4, 5)
    cells = [(i, j if dim == 3 else 0, k) for i in offsets for k in offsets
             for j in (offsets if dim == 3 else [0])]
    integral = {True: 0.0, False: 0.0}
    sampled = 0.0
    for i, j, k in cells:
        r = (-i * dx, -j * dx, -k * dx)
        share = kernel_cell_integral(kernel, *r, dx, dim, alpha, h)
        wall = i <= -1
        integral[wall] += share
        if wall:
            sampled += kernel_value(kernel, np.linalg.norm(r) / h, alpha) * dx**dim
    assert integral[True] == pytest.approx(exact, rel=0.01)
    assert abs(sampled / exact - 1.0) > 0.05
    assert integral[True] + integral[False] == pytest.approx(1.0, abs=1e-4)
