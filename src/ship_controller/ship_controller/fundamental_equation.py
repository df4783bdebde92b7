"""The Udwadia-Kalaba fundamental equation: the constraint force Q^c (paper eqs. 34-35)."""

from __future__ import annotations

import numpy as np

from ship_plant.kinematics import Array


def matrix_square_roots(M: Array) -> tuple[Array, Array]:
    """(M^1/2, M^-1/2) of a symmetric positive definite M, by eigh."""
    eigenvalues, vectors = np.linalg.eigh(0.5 * (M + M.T))
    if not np.all(eigenvalues > 0):
        raise ValueError("the mass matrix must be symmetric positive definite")
    root = np.sqrt(eigenvalues)
    return (vectors * root) @ vectors.T, (vectors / root) @ vectors.T


class ConstraintForce:
    """Q^c = M^1/2 (A M^-1/2)^+ (b - A a), a = M^-1 Q, for a constant mass matrix M.

    Q^c is the force of least Q^cT M^-1 Q^c for which A nu_dot = b holds (Gauss's
    principle).  For constraints that conflict (A nu_dot = b has no solution), the
    pseudo-inverse gives the least-squares compromise in the M^-1/2 metric.
    """

    def __init__(self, M: Array) -> None:
        self.M = np.array(M, dtype=float)
        self.M_inv = np.linalg.inv(self.M)
        self.M_half, self.M_inv_half = matrix_square_roots(self.M)

    def __call__(self, A: Array, b: Array, Q: Array) -> Array:
        a = self.M_inv @ Q
        return self.M_half @ (np.linalg.pinv(A @ self.M_inv_half) @ (b - A @ a))

    def residual(self, A: Array, b: Array, Q: Array, Qc: Array) -> Array:
        """A nu_dot - b with nu_dot = M^-1 (Q + Q^c): zero when the constraints are met."""
        return A @ (self.M_inv @ (Q + Qc)) - b
