"""``--method aco``: the paper's "ACO" baseline (ref 15, never defined in the text).

This reading is a MAX-MIN Ant System (T. Stuetzle and H. H. Hoos, "MAX-MIN Ant System",
Future Generation Computer Systems 16, 2000; M. Dorigo and T. Stuetzle, *Ant Colony
Optimization*, MIT Press, 2004) on the turning-point graph, with the two ends of a row
paired (eq 7):

* An ant stands at the launch point or at the exit end of its last row and picks the
  next unflown oriented row ``o`` with probability ``∝ tau[s, o]^alpha * eta[s, o]^beta``,
  ``eta = 1 / (transit time + eps)`` (times averaged over the fleet, ``eps`` 1 % of the
  mean arc time). With ``q0 > 0`` it takes the best-looking row with probability ``q0``
  (the pseudo-random proportional rule of Ant Colony System).
* Its *giant* sequence of all rows is cut optimally into at most M launch-ordered pieces
  by :func:`cppmodel.routing.split.split_makespans` (eq 3's delays, min-max, flight limit).
* Pheromone evaporates at rate ``rho``; the iteration-best and the global-best ants
  deposit ``1 / makespan`` on their arcs; ``tau`` is kept in ``[tau_max / (4R), tau_max]``
  with ``tau_max = 1 / (rho * best makespan)``; every arc starts at ``tau_max``.
* Targets first: each ant also draws which UAV owns each target row, from the owner
  assignments that keep ``max_per_uav``, with probability ``∝ prod tau_own^alpha`` (a
  second pheromone table, updated like the first). Owned target rows form the UAV's head
  (priority order, fixed orientation); the giant covers the other rows.

Everything is vectorised over the colony with numpy and seeded by ``seed``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cppmodel.plans.targets import PriorityRows
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.budget import Budget, Clock
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.codes import decode
from cppmodel.routing.heads import TooManyOwners, feasible_owners, head_arrays, heads_of
from cppmodel.routing.split import best_split, limit_message, piece_costs, split_makespans, wall_note


@dataclass(frozen=True)
class AcoParams:
    """ACO settings (the ``[aco]`` config table); ``--iterations`` overrides ``iterations``."""

    ants: int = param(32, "ants per iteration")
    iterations: int = param(400, "iterations of the colony")
    alpha: float = param(1.0, "weight of the pheromone")
    beta: float = param(3.0, "weight of the heuristic 1 / transit time")
    rho: float = param(0.1, "evaporation rate in (0, 1]")
    q0: float = param(0.0, "probability of the greedy (ACS) choice, in [0, 1]; 0 is pure MMAS")
    time_limit_s: float = param(20.0, "wall-clock safety net in seconds (reported when it stops the colony)")

    def __post_init__(self) -> None:
        if not 1 <= self.ants <= 100_000:  # each ant holds a row of 2R flags and a giant of R rows
            raise ValueError("ants", "must lie in 1-100,000")
        if self.iterations < 1:
            raise ValueError("iterations", "must be at least 1")
        for name in ("alpha", "beta"):
            if getattr(self, name) < 0:
                raise ValueError(name, "must be at least 0")
        if not 0 < self.rho <= 1:
            raise ValueError("rho", "must lie in (0, 1]")
        if not 0 <= self.q0 <= 1:
            raise ValueError("q0", "must lie in [0, 1]")
        if self.time_limit_s <= 0:
            raise ValueError("time_limit_s", "must be positive")


def _heuristic(graph: Graph) -> np.ndarray:
    """``eta[s, o]``: state 0 is the launch point, state ``o' + 1`` the exit of ``o'``."""
    t = graph.times.mean(axis=0)
    n_or = 2 * graph.n_rows
    state_node = np.concatenate([[0], (np.arange(n_or) ^ 1) + 1])
    transit = t[state_node][:, np.arange(n_or) + 1]
    return 1.0 / (transit + 0.01 * float(t.mean()) + 1e-12)


def _scaled(log_w: np.ndarray) -> np.ndarray:
    """``exp(log_w)`` with each row divided by its largest entry: the same draws as the raw
    weights, without overflow for large ``alpha``/``beta`` (a row of no finite weight is all ones)."""
    top = np.max(log_w, axis=1, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    w = np.exp(np.nan_to_num(log_w - top, nan=-np.inf, posinf=0.0))
    w[~(w.max(axis=1) > 0)] = 1.0
    return w


def _construct(w: np.ndarray, free: np.ndarray, ants: int, q0: float,
               rng: np.random.Generator) -> np.ndarray:
    """Giants (ants, len(free)) drawn from the weights ``w = tau^alpha eta^beta``."""
    n_or = w.shape[1]
    allowed = np.zeros((ants, n_or), dtype=bool)
    allowed[:, np.concatenate([2 * free, 2 * free + 1])] = True
    cur = np.zeros(ants, dtype=int)
    ar = np.arange(ants)
    out = np.empty((ants, len(free)), dtype=int)
    for p in range(len(free)):
        wp = w[cur] * allowed
        none = ~(wp.sum(axis=1) > 0)  # every allowed weight underflowed: draw among them evenly
        wp[none] = allowed[none]
        cum = np.cumsum(wp, axis=1)
        u = rng.random(ants) * cum[:, -1]
        pick = np.minimum((cum <= u[:, None]).sum(axis=1), n_or - 1)
        if q0 > 0:
            pick = np.where(rng.random(ants) < q0, wp.argmax(axis=1), pick)
        out[:, p] = pick
        allowed[ar, pick] = False
        allowed[ar, pick ^ 1] = False
        cur = pick + 1
    return out


def _deposit(tau: np.ndarray, tau_own: np.ndarray, giant: np.ndarray, owner: np.ndarray,
             amount: float) -> None:
    """Add ``amount`` on a giant's arcs and on its owner choices."""
    states = np.concatenate([[0], giant + 1])[:len(giant)].astype(int)
    tau[states, giant] += amount
    tau_own[np.arange(len(owner)), owner] += amount


def solve_aco(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
              params: AcoParams = AcoParams(), seed: int = 0, clock: Clock | None = None) -> Plan:
    """A min-max coverage plan by MAX-MIN Ant System + optimal split (seeded).

    Parameters
    ----------
    graph : Graph
        The turning-point graph (fleet, delays, optional flight limit).
    instance : str
        Instance name recorded in the plan.
    prio : PriorityRows, optional
        Target rows in priority order: each UAV flies the ones it owns first, in that
        order and direction, with at most ``prio.max_per_uav`` targets per UAV.
    params : AcoParams
        Settings; see the class.
    seed : int
        Seed of the only random generator used: the same seed gives the same plan
        (unless the wall-clock safety net cuts the run short, which the plan says).
    clock : Clock, optional
        The budget's clock (default: ``params.time_limit_s`` from now).

    Returns
    -------
    Plan
        ``status="feasible"``, ``solver="aco"``, ``bound_min=None``, stats
        ``iterations``, ``evaluations``, ``seed``; or a ``no_solution`` plan with a
        one-sentence message when the flight limit or the target cap cannot be kept.
    """
    t0 = time.perf_counter()
    clock = clock or Budget(params.time_limit_s).start()
    method = "aco"
    rng = np.random.default_rng(seed)
    R, M, p = graph.n_rows, graph.uavs, params
    try:
        owners = feasible_owners(prio, M)
    except TooManyOwners as many:
        return no_plan(instance=instance, method=method, status="no_solution", solver="aco",
                       message=many.sentence("aco"), solve_seconds=time.perf_counter() - t0, stats={"seed": seed})
    if len(owners) == 0:
        return no_plan(instance=instance, method=method, status="no_solution", solver="aco",
                       message=f"aco: {sum(prio.counts)} targets cannot be shared among {M} UAVs "
                               f"with at most {prio.max_per_uav} targets each; add UAVs or cluster the targets.",
                       solve_seconds=time.perf_counter() - t0, stats={"seed": seed})
    heads = [head_arrays(graph, heads_of(prio, o, M)) for o in owners]
    hf, he, hu = (np.stack([h[i] for h in heads]) for i in range(3))
    targets = set(prio.rows) if prio is not None else set()
    free = np.array([r for r in range(R) if r not in targets], dtype=int)
    log_eta_b = p.beta * np.log(_heuristic(graph))
    tau = np.ones((2 * R + 1, 2 * R))
    tau_own = np.ones((owners.shape[1], M))
    best = (np.inf, None, None)
    evaluations, it = 0, 0
    for it in range(1, clock.iterations(p.iterations) + 1):
        giants = _construct(_scaled(p.alpha * np.log(tau) + log_eta_b), free, p.ants, p.q0, rng)
        weight = _scaled(p.alpha * np.log(tau_own[np.arange(owners.shape[1]), owners]).sum(axis=1)[None, :])[0]
        pick = rng.choice(len(owners), size=p.ants, p=weight / weight.sum())
        z = split_makespans(piece_costs(graph, giants, hf[pick], he[pick], hu[pick]))
        evaluations += p.ants
        ib = int(np.argmin(z))
        if z[ib] < best[0] - 1e-12:
            if not np.isfinite(best[0]):
                tau[:], tau_own[:] = 1.0 / (p.rho * z[ib]), 1.0 / (p.rho * z[ib])
            best = (float(z[ib]), giants[ib].copy(), owners[pick[ib]].copy())
        if np.isfinite(best[0]):
            tau_max = 1.0 / (p.rho * best[0])
            tau *= 1.0 - p.rho
            tau_own *= 1.0 - p.rho
            _deposit(tau, tau_own, giants[ib], owners[pick[ib]], 1.0 / float(z[ib]))
            _deposit(tau, tau_own, best[1], best[2], 1.0 / best[0])
            np.clip(tau, tau_max / (4 * R), tau_max, out=tau)
            np.clip(tau_own, tau_max / (4 * R), tau_max, out=tau_own)
        clock.report(lambda: f"aco: iteration {it}, best makespan {best[0]:.4f} min, {clock.elapsed:.0f} s")
        if clock.expired():
            break
    stats = {"iterations": it, "evaluations": evaluations, "seed": seed, "ants": p.ants, "wall_limit_hit": clock.hit}
    if not np.isfinite(best[0]):
        return no_plan(instance=instance, method=method, status="no_solution", solver="aco",
                       message=limit_message(graph, "aco"), stats=stats,
                       solve_seconds=time.perf_counter() - t0)
    split = best_split(graph, best[1].tolist(), heads_of(prio, best[2], M))
    seqs = [decode(r) for r in split.routes]
    return make_plan(graph, seqs, instance=instance, method=method, status="feasible",
                     solve_seconds=time.perf_counter() - t0, solver="aco", stats=stats,
                     message=wall_note(clock, f"{it} iterations"))


def _solve(problem: Problem, params: AcoParams, budget: Budget, seed: int) -> Plan:
    return solve_aco(problem.graph, instance=problem.name, prio=problem.prio, params=params, seed=seed,
                     clock=budget.start(problem.progress))


ACO = Method("aco", "heuristic", "the paper's ACO baseline: MAX-MIN ant system with an optimal split (seeded)",
             _solve, AcoParams, "aco", stochastic=True, dense=True)
ACO_PRIORITY = Method("aco-priority", "heuristic", "aco with targets first", _solve, AcoParams, "aco",
                      targets="need", stochastic=True, dense=True)
