"""Checks every plant's tests share: exact factorisations and the Euler view of (3.62)."""

import numpy as np

from flightfaux.models.base import numerical_jacobian


def assert_exact_sdcs(model, x, u, d, names):
    """A(x)x + B(x)u + D1(x)d == f(x, u, d) for each parameterisation in ``names``.

    Only rounding separates the two sides (a few dozen operations of ~1e-16 each,
    sin(x3)/x3 included), so 1e-9 of the summed terms' size is loose, while a
    wrong entry or sign is O(1).
    """
    Bx, D1 = model.B(x), model.D1(x)
    f = model.rhs(x, [u], [d])
    for name in names:
        A = model.A_continuous(x, name=name)
        scale = np.abs(A) @ np.abs(x) + np.abs(Bx).ravel() * abs(u) + np.abs(D1).ravel() * abs(d) + 1.0
        assert np.all(np.abs(A @ x + Bx[:, 0] * u + D1[:, 0] * d - f) <= 1e-9 * scale), name


def assert_euler_view(model, Ts, x, u, d, names):
    """model.euler(Ts) steps x + Ts f, and I + Ts A, Ts B, Ts D1 reproduce that step (3.62)."""
    disc = model.euler(Ts)
    expected = x + Ts * model.rhs(x, [u], [d])
    assert np.allclose(disc.step(x, [u], [d]), expected, rtol=0,
                       atol=1e-12 * (1 + np.abs(expected).max()))
    for name in names:
        m = disc.using(name)
        step = m.A(x) @ x + m.B(x)[:, 0] * u + m.D1(x)[:, 0] * d
        assert np.allclose(step, expected, rtol=1e-9, atol=1e-9), name


def assert_balanced(*equations):
    """Each equation of motion, as its terms moved to one side, sums to zero: only the
    rounding of a few operations, relative to the size of the terms, separates them."""
    for terms in equations:
        assert abs(sum(terms)) <= 1e-10 * (1 + sum(abs(t) for t in terms))


def assert_jacobian_is_the_finite_difference(model, x):
    """The analytic Jacobian "AJ" at x against central differences of f (u = d = 0).

    numerical_jacobian steps h ~ 1e-6 max(1, |x_i|): truncation ~h^2 |f'''| and rounding
    ~1e-16 |f| / h stay below 1e-7 of the largest entry for these plants; 1e-6 leaves margin.
    """
    J_fd = numerical_jacobian(lambda z: model.rhs(z, [0.0], [0.0]), x)
    J = model.A_continuous(x, name="AJ")
    assert np.allclose(J, J_fd, rtol=1e-6, atol=1e-6 * (1 + np.abs(J).max()))
