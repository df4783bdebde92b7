"""First-order Gauss-Markov bias, discretised exactly.

    db/dt = -b / tau + w(t),  stationary standard deviation sigma

Over a step dt the exact discretisation is b_{k+1} = phi b_k + w_k with phi = exp(-dt / tau)
and w_k ~ N(0, sigma^2 (1 - phi^2)): the variance stays sigma^2 at every step (the process
starts from its stationary distribution), and the autocovariance at lag n steps is
sigma^2 phi^n = sigma^2 exp(-n dt / tau), whatever dt is (Maybeck 1979, sec. 4.9;
Brown & Hwang, Introduction to Random Signals and Applied Kalman Filtering, 4th ed., 2012, sec. 2.9).
"""

from __future__ import annotations

import math

import numpy as np


def transition(dt: float, tau: float) -> float:
    """phi = exp(-dt / tau): the factor the bias keeps over a step."""
    if not (dt > 0 and tau > 0):
        raise ValueError(f"Gauss-Markov: dt = {dt} and tau = {tau} must both be above 0")
    return math.exp(-dt / tau)


def driving_sd(sigma: float, dt: float, tau: float) -> float:
    """Standard deviation of the step's driving noise w_k: sigma sqrt(1 - phi^2)."""
    phi = transition(dt, tau)
    return sigma * math.sqrt(max(0.0, 1.0 - phi * phi))


class GaussMarkov:
    """A vector of independent first-order Gauss-Markov biases, stepped with its own generator.

    sigma and tau per component (broadcast to size); sigma 0 gives a bias of 0 throughout.
    """

    def __init__(self, sigma, tau, dt: float, rng: np.random.Generator, size: int = 1) -> None:
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (size,)).copy()
        self.tau = np.broadcast_to(np.asarray(tau, dtype=float), (size,)).copy()
        if np.any(self.sigma < 0):
            raise ValueError(f"Gauss-Markov: sigma {self.sigma.tolist()} must be 0 or more")
        self.phi = np.array([transition(dt, t) for t in self.tau])
        self.w_sd = self.sigma * np.sqrt(np.maximum(0.0, 1.0 - self.phi**2))
        self.rng = rng
        self.value = self.sigma * rng.standard_normal(size)  # stationary from the start

    def step(self) -> np.ndarray:
        """Advance one dt; the new bias."""
        self.value = self.phi * self.value + self.w_sd * self.rng.standard_normal(self.value.size)
        return self.value
