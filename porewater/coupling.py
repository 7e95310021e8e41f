"""One theta-step of Darcy flow on the grid solved with the DEM by the fixed-stress split (Kim,
Tchelepi & Juanes 2011; docs/method.md s.11), LAMMPS-free: the DEM is a trial, p -> the nodes'
pore-volume increase since the step's start (porewater.grid_stages.GridTrial).

Per free node, dV the pore-volume increase over the step (the transpose of the coupling),

    r_i(p) = dV_i(p) + c_i + [C (p - p_old)]_i + dt [theta K p + (1 - theta) K p_old]_i

c the residual the earlier steps left (carried, so that the run's balance closes to the last
step's), C = n C_w M the water's storage, K the conductance (postproc.grid_flow). One iteration
solves the flow with the skeleton's dependence on p replaced by a stabilising storage S_fs = m_v M
(the drained 1D compressibility's consistent storage: a local skeleton's exact one),

    (S_fs + C + theta dt K) (p^{k+1} - p^k) = -r(p^k),

then brings the DEM to equilibrium at p^{k+1} and measures dV. The start of a time step is in
equilibrium at p_old with dV = 0, so its first flow solve needs no DEM. With anderson_depth > 0
the same fixed-point map is accelerated by scipy.optimize.anderson (Anderson mixing, alpha = 1),
whose stopping test is the same balance (||(S_fs + A) F|| = ||r||). Converged when every free
node's |r_i| <= tolerance m_v V_i u_i (V_i = int N_i dV); a residual that has not fallen below
0.7 of its best for `stall` trials ends the step (stalled) with the best trial's state."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.optimize import NoConvergence, anderson
from scipy.sparse.linalg import splu

from postproc.grid_flow import Flow


@dataclass
class CoupledStep:
    """The balance of one theta-step (dt = 0: an undrained loading, sealed)."""
    flow: Flow
    water_storage: sp.spmatrix  # C = n C_w M
    stabilisation: sp.spmatrix  # S_fs
    p_old_pa: np.ndarray
    dt_s: float
    theta: float
    carried_m3: np.ndarray  # per node

    def residual(self, p_pa, dv_m3) -> np.ndarray:
        """r on the free nodes, zero on the fixed ones (postproc.grid_flow.Flow.residual) plus the carried part."""
        r = self.flow.residual(p_pa, self.p_old_pa, dv_m3, self.water_storage, self.dt_s, self.theta)
        r[self.flow.free] += self.carried_m3[self.flow.free]
        return r

    def outflow_m3(self, p_pa) -> np.ndarray:
        """Net Darcy outflow of each node over the step (m3), theta-weighted; its sum over the free
        nodes is what left through the drained faces and drains."""
        k = self.flow.conductance_matrix
        return self.dt_s * (self.theta * (k @ p_pa) + (1 - self.theta) * (k @ self.flow.held(self.p_old_pa)))


@dataclass
class CoupledSolution:
    p_pa: np.ndarray
    dv_m3: np.ndarray
    residual_m3: np.ndarray
    stop: str  # "balance" or "stalled"
    trials: int  # DEM equilibria
    history: list = field(default_factory=list)  # the largest scaled residual after each trial


class _Stalled(Exception):
    pass


def solve_step(step: CoupledStep, trial, scale_m3, tolerance: float, max_trials: int, start_dv_m3=None,
               start_p_pa=None, anderson_depth: int = 0, stall: int = 3) -> CoupledSolution:
    """r(p) = 0 for one step. start_dv_m3: dV known at p_old (the step's start, in equilibrium: 0);
    None: the first trial is at start_p_pa (an undrained loading's guess). The DEM holds the
    returned state (the best trial's)."""
    flow = step.flow
    free = flow.free
    scale = np.asarray(scale_m3, float)[free]
    a = (step.stabilisation + step.water_storage + step.theta * step.dt_s * flow.conductance_matrix).tocsr()
    lhs = a[free][:, free]
    lu = splu(lhs.tocsc())
    history, best, last, trials = [], {}, {}, [0]

    def full(p_free):
        p = np.zeros(len(step.p_old_pa))
        p[free] = p_free
        return p

    def evaluate(p_free):
        """One DEM equilibrium at p: its residual, kept if the best so far."""
        p = full(p_free)
        dv = np.asarray(trial(p), float)
        trials[0] += 1
        r = step.residual(p, dv)
        worst = float(np.max(np.abs(r[free]) / scale)) if free.any() else 0.0
        history.append(worst)
        last.update(worst=worst, p=p, dv=dv, r=r)
        if not best or worst < best["worst"]:
            best.update(last)
        return r

    def stalled() -> bool:
        return len(history) > stall and min(history[-stall:]) > 0.7 * min(history[:-stall])

    if start_dv_m3 is not None:  # the step's start: in equilibrium at p_old, no DEM needed
        p0 = step.p_old_pa.copy()
        r = step.residual(p0, np.asarray(start_dv_m3, float))
        p_free = p0[free] - lu.solve(r[free])
    else:
        p_free = np.asarray(start_p_pa, float)[free].copy()
    if anderson_depth <= 0:
        while True:
            r = evaluate(p_free)
            if history[-1] <= tolerance or trials[0] >= max_trials or stalled():
                break
            p_free = p_free - lu.solve(r[free])
    else:
        def mapped(x):  # F(p) = g(p) - p, g the fixed-stress map
            if history and (history[-1] <= tolerance or stalled()):
                raise _Stalled  # the balance closed (or stopped falling) at the last trial
            return -lu.solve(evaluate(x)[free])

        def balance_norm(f):
            return float(np.max(np.abs(lhs @ f) / scale)) if np.all(np.isfinite(f)) else np.inf

        try:
            anderson(mapped, p_free, alpha=1.0, M=anderson_depth, f_tol=tolerance, tol_norm=balance_norm,
                     line_search=None, maxiter=max_trials)
        except (NoConvergence, _Stalled):
            pass
    if last["worst"] > best["worst"]:  # leave the DEM at the best trial's pressures, measured again
        evaluate(best["p"][free])
    stop = "balance" if last["worst"] <= tolerance else "stalled"
    return CoupledSolution(last["p"], last["dv"], last["r"], stop, trials[0], history)
