"""Property tests of Q^c with random M, A, b, Q."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ship_controller.fundamental_equation import ConstraintForce


def random_problem(seed: int, m: int):
    rng = np.random.default_rng(seed)
    L = rng.normal(size=(6, 6))
    M = L @ L.T + 6 * np.eye(6) * rng.uniform(0.1, 10)
    return M, rng.normal(size=(m, 6)), rng.normal(size=m), rng.normal(size=6) * 10


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 5))
def test_constraints_hold_after_qc(seed, m):
    M, A, b, Q = random_problem(seed, m)
    force = ConstraintForce(M)
    solution = force.solve(A, b, Q)
    # exact only where the rows are not near-conflicting (random rows can be: the damped
    # compromise is tested below); found by hypothesis at m = 5, sigma ratio < 1e-2
    assume(not solution.damped)
    np.testing.assert_allclose(
        force.residual(A, b, Q, solution.force), 0.0, atol=1e-9 * (1 + np.abs(b).max())
    )


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 5))
def test_qc_has_the_least_m_inverse_norm_of_all_feasible_forces(seed, m):
    M, A, b, Q = random_problem(seed, m)
    force = ConstraintForce(M)
    Qc = force(A, b, Q)
    # Every feasible force is Qc + w with A M^-1 w = 0: w = M N z, N a null-space basis of A.
    null = np.linalg.svd(A)[2][m:].T
    rng = np.random.default_rng(seed)
    cost = Qc @ force.M_inv @ Qc
    for _ in range(20):
        w = M @ null @ rng.normal(size=null.shape[1])
        alternative = Qc + w
        np.testing.assert_allclose(
            force.residual(A, b, Q, alternative), 0.0, atol=1e-8 * (1 + np.abs(b).max())
        )
        assert alternative @ force.M_inv @ alternative >= cost - 1e-9 * (1 + cost)


def test_pseudo_inverse_form_equals_the_a_transpose_form():
    M, A, b, Q = random_problem(11, 3)
    force = ConstraintForce(M)
    M_inv = np.linalg.inv(M)
    a = M_inv @ Q
    expected = A.T @ np.linalg.pinv(A @ M_inv @ A.T) @ (b - A @ a)  # paper eq. 34
    np.testing.assert_allclose(force(A, b, Q), expected, rtol=1e-10, atol=1e-10)


def test_the_same_constraint_twice_gives_the_same_qc():
    M, A, b, Q = random_problem(5, 2)
    force = ConstraintForce(M)
    np.testing.assert_allclose(
        force(np.vstack([A, A[:1]]), np.r_[b, b[:1]], Q), force(A, b, Q), rtol=1e-9, atol=1e-9
    )


def test_conflicting_constraints_give_the_least_squares_compromise():
    M, _, _, Q = random_problem(9, 1)
    force = ConstraintForce(M)
    row = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    A, b = np.vstack([row, row]), np.array([1.0, 2.0])  # p_dot = 1 and p_dot = 2
    Qc = force(A, b, Q)
    assert np.all(np.isfinite(Qc))
    p_dot = (force.M_inv @ (Q + Qc))[3]
    assert p_dot == pytest.approx(1.5, rel=1e-9)  # the mean: least squares
    np.testing.assert_allclose(force.residual(A, b, Q, Qc), [0.5, -0.5], atol=1e-9)


@pytest.mark.parametrize("m", [1, 2, 3, 4, 6, 8])
def test_row_jacobi_svd_is_an_svd_with_numpys_singular_values(m):
    """W = U diag(sigma) V^T, U orthogonal, the rows of the result orthogonal, sigma numpy's."""
    from ship_controller.fundamental_equation import _row_jacobi_svd

    rng = np.random.default_rng(m)
    for trial in range(200):
        W = rng.normal(size=(m, 6)) * 10.0 ** rng.uniform(-3, 3, size=(m, 1))
        if m >= 2 and trial % 4 == 0:
            W[1] = 1.5 * W[0] + 1e-9 * rng.normal(size=6)  # near dependent
        rows, U, sigma = W.copy(), np.empty((m, m)), np.empty(m)
        _row_jacobi_svd(rows, U, sigma)
        np.testing.assert_allclose(U @ rows, W, rtol=0, atol=1e-13 * np.abs(W).max())
        np.testing.assert_allclose(U.T @ U, np.eye(m), atol=1e-13)
        gram = rows @ rows.T
        off = gram - np.diag(np.diag(gram))
        assert np.abs(off).max() <= 1e-13 * sigma.max() ** 2
        np.testing.assert_allclose(
            np.sort(sigma)[::-1][: min(m, 6)],
            np.linalg.svd(W, compute_uv=False),
            rtol=1e-12,
            atol=1e-14 * sigma.max(),
        )
