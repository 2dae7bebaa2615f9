"""``--method auto`` (the default of ``solve``): the proven optimum where it fits, else ``fast``.

Before anything is allocated, the exact DP's time and memory are estimated from the row
count and the fleet (:func:`cppmodel.methods.exact.too_big`, the ``[exact]`` limits).
Where the DP fits, ``exact`` (or ``priority-exact`` when the instance has targets) runs
and proves its plan optimal; otherwise ``fast`` plans the area within the budget, and
the pipeline attaches the best proven lower bound. The plan says which ran: its
``stats.ran`` and its message.
"""

from __future__ import annotations

from cppmodel.budget import Budget
from cppmodel.methods import exact, fast
from cppmodel.methods.base import Method, NoParams, Problem
from cppmodel.plans.plan import Plan


def _params(problem: Problem, name: str, default):
    return problem.params_of(name) if problem.params_of is not None else default


def choose(problem: Problem) -> str:
    """The method auto runs on this problem."""
    ex = _params(problem, "exact", exact.ExactParams())
    if exact.too_big(problem.graph, ex, problem.prio) is None:
        return "priority-exact" if problem.prio is not None else "exact"
    return "fast"


def _solve(problem: Problem, params: NoParams, budget: Budget, seed: int) -> Plan:
    name = choose(problem)
    if name == "fast":
        plan = fast.METHOD.solve(problem, _params(problem, "fast", fast.METHOD.params()), budget, seed)
        why = "the exact DP does not fit"
    else:
        plan = exact.EXACT.solve(problem, _params(problem, "exact", exact.ExactParams()), budget, seed)
        why = "the exact DP fits"
    note = f"auto ran {name} ({problem.graph.n_rows} rows: {why})"
    return plan.with_(stats={**plan.stats, "ran": name}, message="; ".join(x for x in (note, plan.message) if x))


METHOD = Method("auto", "heuristic", "exact (or priority-exact with targets) where the DP fits, else fast; "
                "the plan says which ran", _solve, targets="use")
