"""One theta-step of Darcy flow on the grid solved with the DEM by the fixed-stress split (Kim,
Tchelepi & Juanes 2011; docs/method.md s.12), LAMMPS-free: the DEM is a trial, p -> the nodes'
pore-volume increase since the step's start (porewater.grid_stages.GridTrial).

Per free node, dV the pore-volume increase over the step (the transpose of the coupling),

    r_i(p) = dV_i(p) + c_i + [C (p - p_old)]_i + dt [theta K p + (1 - theta) K p_old]_i

c the residual the earlier steps left (carried, so that the run's balance closes to the last
step's), C = n C_w M the water's storage, K the conductance (postproc.grid_flow). One iteration
solves the flow with the skeleton's dependence on p replaced by a stabilising storage S_fs = m_v
(M + l^2 L) (the drained 1D compressibility's consistent storage, a local skeleton's exact one, made
stiffer for modes shorter than l, where the DEM's nodal response is grain-scale rearrangement;
porewater.field.FieldModel.skeleton_storage),

    (S_fs + C + theta dt K) (p^{k+1} - p^k) = -r(p^k),

then brings the DEM to equilibrium at p^{k+1} and measures dV. The start of a time step is in
equilibrium at p_old with dV = 0, so its first flow solve needs no DEM. Converged when every free
node's |r_i| <= tolerance m_v V_i u_i (V_i = int N_i dV); a residual that has not fallen below
0.7 of its best for `stall` trials ends the step (stalled) with the best trial's state.

The split converges when S_fs is at least about half the skeleton's own storage in every mode
(Kim et al. 2011; postproc/fixed_stress.py). A frictional skeleton at a low effective stress is
softer than m_v M where the field's gradient is steep, and rearranges non-smoothly; so each
trial's measured response also corrects the model along the trial's step (Broyden's good update,
the secant the split's stabilisation lacks), kept over the last few trials and carried from step
to step (SecantModel): a quasi-Newton iteration started from the fixed-stress split, whose cost
per iteration is one DEM equilibrium and one sparse solve whatever the number of nodes."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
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
    tie: sp.spmatrix | None = None  # nodes x unknowns (0/1): nodes that share one pressure; None: each its own

    def residual(self, p_pa, dv_m3) -> np.ndarray:
        """r on the free nodes, zero on the fixed ones (postproc.grid_flow.Flow.residual) plus the carried part."""
        r = self.flow.residual(p_pa, self.p_old_pa, dv_m3, self.water_storage, self.dt_s, self.theta)
        r[self.flow.free] += self.carried_m3[self.flow.free]
        return r

    def unknowns(self) -> sp.csc_matrix:
        """T restricted to the free unknowns (nodes x unknowns, 0/1): those with no node held at 0;
        p = T q, and a node vector's sum over each unknown's nodes is T^T v."""
        n = len(self.p_old_pa)
        tie = sp.identity(n, format="csr") if self.tie is None else self.tie.tocsr()
        free = np.asarray(tie.T @ self.flow.fixed.astype(float)).ravel() == 0
        return tie[:, free].tocsc()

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


class SecantModel:
    """The DEM's response dV(p) near the last trial: dV ~ dV_k + J (p - p_k), J = S_fs + U V^T on the
    free nodes, S_fs the stabilisation (sparse) and U V^T the last `memory` of Broyden's good
    updates along the trials' steps (limited memory: the skeleton stiffens as it consolidates, so
    old secants go stale). Carried from step to step; a solve with J is a sparse LU and Woodbury's
    identity for the low-rank part: its cost does not grow with the nodes beyond the sparse solve."""

    def __init__(self, updates=(), memory: int = 8):
        self.memory = memory
        self.u = [np.asarray(a, float) for a, _ in updates]
        self.v = [np.asarray(b, float) for _, b in updates]

    def to_list(self) -> list:
        return [[a.tolist(), b.tolist()] for a, b in zip(self.u, self.v)]

    def apply(self, base, dp):
        out = base @ dp
        for a, b in zip(self.u, self.v):
            out = out + a * (b @ dp)
        return out

    def update(self, base, dp, ddv) -> None:
        """J += (ddv - J dp) dp^T / (dp . dp)."""
        self.u.append((ddv - self.apply(base, dp)) / float(dp @ dp))
        self.v.append(dp.copy())
        del self.u[:-self.memory], self.v[:-self.memory]

    def solver(self, lhs_sparse):
        """x = (lhs + U V^T)^-1 r, lhs the sparse part (S_fs + C + theta dt K)."""
        lu = splu(lhs_sparse.tocsc())
        if not self.u:
            return lu.solve
        u = np.column_stack(self.u)
        v = np.column_stack(self.v)
        au = np.column_stack([lu.solve(c) for c in u.T])
        small = np.eye(len(self.u)) + v.T @ au

        def solve(r):
            x = lu.solve(r)
            return x - au @ np.linalg.solve(small, v.T @ x)
        return solve


def solve_step(step: CoupledStep, trial, scale_m3, tolerance: float, max_trials: int, start_dv_m3=None,
               start_p_pa=None, bounds=(-np.inf, np.inf), model: SecantModel | None = None,
               stall: int = 3) -> CoupledSolution:
    """r(p) = 0 for one step, in the unknowns q of step.tie (p = T q; the balance of the nodes that
    share an unknown is their sum, T^T r). start_dv_m3: dV known at p_old (the step's start, in
    equilibrium: 0); None: the first trial is at start_p_pa (an undrained loading's guess). Every
    iterate is held within bounds (Pa). model: the secant model carried from the last step (updated
    in place). The DEM holds the returned state (the best trial's)."""
    flow = step.flow
    n = len(step.p_old_pa)
    t = step.unknowns()
    project = lambda v: np.asarray(t.T @ v).ravel()  # noqa: E731  nodes -> unknowns (sums)
    scale = project(np.asarray(scale_m3, float))
    base = (t.T @ step.stabilisation @ t).tocsr()
    rest = (t.T @ (step.water_storage + step.theta * step.dt_s * flow.conductance_matrix) @ t).tocsr()
    counts = project(np.ones(n))
    model = SecantModel() if model is None else model
    lo, hi = bounds
    history, best, last = [], {}, {}

    def evaluate(q):
        """One DEM equilibrium at p = T q: its residual (per unknown), kept if the best so far."""
        p = np.asarray(t @ q).ravel()
        dv = np.asarray(trial(p), float)
        r = step.residual(p, dv)
        rq = project(r)
        worst = float(np.max(np.abs(rq) / scale)) if t.shape[1] else 0.0
        history.append(worst)
        last.update(worst=worst, p=p, dv=dv, r=r)
        if not best or worst < best["worst"]:
            best.update(last, q=q.copy())
        return rq

    def stalled() -> bool:
        return len(history) > stall and min(history[-stall:]) > 0.7 * min(history[:-stall])

    solve = model.solver(base + rest)
    q_old = project(step.p_old_pa) / counts
    if start_dv_m3 is not None:  # the step's start: in equilibrium at p_old, no DEM needed
        q_prev, dv_prev = q_old, project(np.asarray(start_dv_m3, float))
        rq = project(step.residual(step.p_old_pa, np.asarray(start_dv_m3, float)))
        q = np.clip(q_prev - solve(rq), lo, hi)
    else:
        q_prev = dv_prev = None
        q = np.clip(project(np.asarray(start_p_pa, float)) / counts, lo, hi)
    while True:
        rq = evaluate(q)
        if history[-1] <= tolerance or len(history) >= max_trials or stalled():
            break
        dv = project(last["dv"])
        if q_prev is not None:
            dq = q - q_prev
            # a step too small to measure (its predicted effect within ten tolerances) would fit
            # the equilibria's own scatter: no update then
            if np.max(np.abs(model.apply(base, dq)) / scale) > 10 * tolerance:
                model.update(base, dq, dv - dv_prev)
                solve = model.solver(base + rest)
        q_prev, dv_prev = q, dv
        q = np.clip(q - solve(rq), lo, hi)
    if last["worst"] > best["worst"]:  # leave the DEM at the best trial's pressures, measured again
        evaluate(best["q"])
    stop = "balance" if last["worst"] <= tolerance else "stalled"
    return CoupledSolution(last["p"], last["dv"], last["r"], stop, len(history), history)
