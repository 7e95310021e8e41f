"""Layer water stiffness solver of the dissipation phase (METHOD.md section 3, phase 5).

Unknowns: beta per layer in [0, 1] (Eq 35 maps beta to K_w); each evaluation is one DEM
equilibration returning the layers' u/u0. Stops when every layer meets Eq 38's relative
tolerance or the absolute floor, or when the residual stops improving (best_attainable);
never loops without end."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import lsq_linear


def stiffness_from_beta(beta, k_water_initial: float, k_solid: float):
    """Eq 35: K_w1 = beta K_w0 / ((1 - beta) K_w0 / K_s + 1)."""
    beta = np.asarray(beta, float)
    return beta * k_water_initial / ((1.0 - beta) * k_water_initial / k_solid + 1.0)


@dataclass
class LayerSolution:
    beta: np.ndarray
    u_ratio: np.ndarray
    stop: list[str]  # per layer: tolerance, floor or best_attainable
    iterations: int  # DEM equilibrations used
    jacobian: np.ndarray  # d(u/u0)/d(beta), carried to the next stage
    history: list[float] = field(default_factory=list)  # max scaled residual per iteration


def _scaled(u_ratio, alpha, tolerance, floor):
    """Residual in units of the allowed error: |r| <= 1 means the layer is converged."""
    return (u_ratio - alpha) / np.maximum(tolerance * alpha, floor)


def _stops(u_ratio, alpha, tolerance, floor) -> list[str]:
    err = np.abs(u_ratio - alpha)
    return ["tolerance" if e <= tolerance * a else "floor" if e <= floor else "best_attainable"
            for e, a in zip(err, alpha)]


REGULARIZATION = 0.01  # relative to the largest singular value of the Jacobian


def finite_difference_jacobian(evaluate, beta, u, step: float = 0.05) -> np.ndarray:
    """d(u/u0)/d(beta) by one-sided differences, stepping inside [0, 1]."""
    jac = np.empty((len(u), len(beta)))
    for k in range(len(beta)):
        h = -step if beta[k] - step >= 0.0 else step
        trial = beta.copy()
        trial[k] += h
        jac[:, k] = (evaluate(trial) - u) / h
    return jac


def solve_broyden(evaluate: Callable[[np.ndarray], np.ndarray], alpha, beta_start, jacobian,
                  tolerance: float, floor: float, max_iterations: int, stall_iterations: int,
                  on_iteration: Callable | None = None) -> LayerSolution:
    """Joint secant solve: bounded least-squares Newton steps with backtracking on a
    Broyden-updated Jacobian (finite differences when none is carried over).

    Steps minimise |u/u0 - alpha| with equal weights: where the targets are reachable
    that is the root whatever the weights; where they are not, it is the fit that keeps
    the mean pore pressure, so the settlement, closest to Terzaghi."""
    alpha = np.asarray(alpha, float)
    n_eval = 0
    last = None  # the beta the DEM holds now

    def trial(beta):
        nonlocal n_eval, last
        n_eval += 1
        last = beta.copy()
        u = evaluate(beta)
        if on_iteration:
            on_iteration(n_eval, float(np.max(np.abs(_scaled(u, alpha, tolerance, floor)))))
        return u

    def converged(u):
        return np.max(np.abs(_scaled(u, alpha, tolerance, floor))) <= 1.0

    beta = np.clip(np.asarray(beta_start, float), 0.0, 1.0)
    u = trial(beta)
    jac = (finite_difference_jacobian(trial, beta, u) if jacobian is None and not converged(u)
           else np.eye(len(alpha)) if jacobian is None else np.array(jacobian, float))
    history = [float(np.linalg.norm(u - alpha))]
    stall = 0
    while not converged(u) and n_eval < max_iterations and stall < stall_iterations:
        # Tikhonov damping of the near-null directions (a layer much stiffer than its
        # neighbours barely affects any pressure: its column of the Jacobian is ~0)
        damping = REGULARIZATION * np.linalg.norm(jac, 2)
        a_aug = np.vstack([jac, damping * np.eye(len(beta))])
        b_aug = np.concatenate([alpha - u, np.zeros(len(beta))])
        step = lsq_linear(a_aug, b_aug, bounds=(-beta, 1.0 - beta)).x
        if np.max(np.abs(step)) < 1e-9:
            break
        length = 1.0
        while True:  # backtracking along the step
            beta_new = np.clip(beta + length * step, 0.0, 1.0)
            u_new = trial(beta_new)
            ds = beta_new - beta
            jac += np.outer((u_new - u) - jac @ ds, ds) / (ds @ ds)  # Broyden's good update
            better = np.linalg.norm(u_new - alpha) < np.linalg.norm(u - alpha)
            if better or length < 0.2 or n_eval >= max_iterations:
                break
            length *= 0.5
        norm_new = float(np.linalg.norm(u_new - alpha))
        stall = 0 if norm_new < 0.97 * min(history) else stall + 1
        history.append(norm_new)
        if better:
            beta, u = beta_new, u_new
    if not np.array_equal(beta, last):
        u = trial(beta)  # leave the DEM in the accepted state
    return LayerSolution(beta, u, _stops(u, alpha, tolerance, floor), n_eval, jac, history)


def solve_bisection(evaluate: Callable[[np.ndarray], np.ndarray], alpha, beta_start,
                    tolerance: float, floor: float, max_iterations: int, stall_iterations: int,
                    on_iteration: Callable | None = None) -> LayerSolution:
    """The paper's bisection (Eqs 37-38, Fig 7), all layers stepped together: first trial
    beta = alpha, bracket [0, 1]; a layer within tolerance keeps its beta."""
    alpha = np.asarray(alpha, float)
    lo, hi = np.zeros_like(alpha), np.ones_like(alpha)
    beta = np.clip(np.asarray(beta_start, float), 0.0, 1.0)
    best, history, stall, n_eval = None, [], 0, 0
    while True:
        u = evaluate(beta)
        n_eval += 1
        r = _scaled(u, alpha, tolerance, floor)
        worst = np.max(np.abs(r))
        history.append(worst)
        if on_iteration:
            on_iteration(n_eval, worst)
        if best is None or worst < best[0] * 0.98:
            best, stall = (worst, beta.copy(), u.copy()), 0
        else:
            stall += 1
        if worst <= 1.0 or n_eval >= max_iterations or stall >= stall_iterations:
            break
        open_ = np.abs(r) > 1.0
        hi = np.where(open_ & (r > 0), beta, hi)  # Q_n > 0: too much pressure left
        lo = np.where(open_ & (r < 0), beta, lo)
        beta = np.where(open_, 0.5 * (lo + hi), beta)
    if not np.array_equal(beta, best[1]):
        beta, u = best[1], evaluate(best[1])
        n_eval += 1
    return LayerSolution(beta, u, _stops(u, alpha, tolerance, floor), n_eval,
                         np.eye(len(alpha)), history)
