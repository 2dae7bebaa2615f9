"""Targets first at row level: ``models/coverage_rows.py`` (eqs 3-9) plus the rule of
section 2.3 as ``priority-exact`` reads it (eqs 10-11's order of search rows).

Each important target has a search row, entered at a given end; the rows are listed in
priority order v = 1..V. A UAV that owns target rows flies them FIRST, in priority order,
each from its entry end, and then the rest of its rows (any order); it owns at most
``cap`` targets. With z[r, k] = 1 when UAV k flies row r (all of eqs 3-9 as in
coverage_rows.py, whose components this model contains unchanged):

    tf_first[v, k]    x[0, entry_v, k] >= z[q_v, k] - sum_{w<v} z[q_w, k]
                      (its first target row is entered straight from the launch point)
    tf_next[w, v, k]  x[exit_w, entry_v, k] >= z[q_w, k] + z[q_v, k] - 1 - sum_{w<l<v} z[q_l, k]
                      (consecutive owned target rows follow each other directly)
    tf_cap[k]         sum_v count_v z[q_v, k] <= cap

Each end has exactly one leg of its UAV (eq5_turning_point), so these fix the start of
the route; the objective is still min max_k T_k (eq 3). Edit coverage_rows.py beside this
file and both models change.

Run it:  pyomo solve models/priority_rows.py DATA.dat --solver=highs
"""

import importlib.util
import math
from pathlib import Path

import pyomo.environ as pyo

_spec = importlib.util.spec_from_file_location("_coverage_rows_for_priority",
                                               Path(__file__).with_name("coverage_rows.py"))
_rows = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_rows)

model = _rows.model  # a fresh copy: this module loaded its own coverage_rows.py
model.name = "priority_rows_targets_first"

# ---------------------------------------------------------------- sets and parameters
model.V = pyo.Param(within=pyo.NonNegativeIntegers, default=0, doc="number of target rows")
model.TGT = pyo.RangeSet(1, model.V, doc="target rows v in priority order (1 first)")
model.q = pyo.Param(model.TGT, within=pyo.NonNegativeIntegers, doc="the row of target row v")
model.entry = pyo.Param(model.TGT, within=pyo.PositiveIntegers, doc="the end node where row q_v is entered")
model.count = pyo.Param(model.TGT, within=pyo.PositiveIntegers, default=1, doc="targets searched on row q_v")
model.cap = pyo.Param(within=pyo.Any, default=math.inf, doc="most targets per UAV, inf: no limit")


def exit_of(m, v):
    """The end node where target row v is left."""
    e = m.entry[v]
    return e + 1 if e % 2 else e - 1


def owned_between(m, k, w, v):
    """How many target rows strictly between w and v (in priority order) UAV k owns."""
    return sum(m.z[m.q[l], k] for l in m.TGT if w < l < v)


# ---------------------------------------------------------------- constraints: targets first
model.tf_first = pyo.Constraint(model.TGT, model.K, rule=lambda m, v, k: m.x[0, m.entry[v], k] >= m.z[m.q[v], k]
                                - owned_between(m, k, 0, v), doc="the first owned target row is entered from launch")


def tf_next_rule(m, w, v, k):
    if w >= v:
        return pyo.Constraint.Skip
    i, j = exit_of(m, w), m.entry[v]
    return m.x[min(i, j), max(i, j), k] >= m.z[m.q[w], k] + m.z[m.q[v], k] - 1 - owned_between(m, k, w, v)


model.tf_next = pyo.Constraint(model.TGT, model.TGT, model.K, rule=tf_next_rule,
                               doc="owned target rows follow each other in priority order, entry to entry")
model.tf_cap = pyo.Constraint(model.K, rule=lambda m, k: pyo.Constraint.Skip if pyo.value(m.cap) == math.inf or
                              pyo.value(m.V) == 0 else sum(m.count[v] * m.z[m.q[v], k] for v in m.TGT) <= m.cap,
                              doc="at most cap targets per UAV")
