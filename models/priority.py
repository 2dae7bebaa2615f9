"""Targets first, eqs 10-11 of Zheng et al. (2024), section 2.3, over a domain decomposition.

The area's rows are decomposed into regions, one per UAV ("multi-location domain
decomposition"): each candidate region b is a block of adjacent rows. A UAV that owns a
region with targets flies their search rows first, in priority order
(n_1 -> n_1' -> ... -> n_v -> n_v'); the last search row splits the rest of the region
into G_q (the rows before it, across the area) and G_v+1 (the rows after it), each
covered boustrophedon from its turning point n_A next to the search row to its boundary
turning point n_B; the two ways o of joining them (G_q first, or G_v+1 first) are
eq 11's min(., .):

    T_sz(b, k) = T_chain + T(G_q) + T(G_v+1) + min_o T_link(o)            (eqs 10, 11)

A region without targets is covered as eqs 3-9 would (its optimal route): T_chain = 0,
its coverage time in T(G_q), nothing else. The data (times per region, UAV and way) come
from cppmodel.methods.priority; this model chooses the regions, gives each to a UAV and
picks the join way, min-max over the UAVs with eq 3's launch delays. The min(., .) is
linearised by the binary choice of o inside w[b, k, o].

``BK`` lists the (region, UAV) pairs the data offers (all of them by default). cppmodel's
solve passes only UAVs that can matter and pairs that can beat an incumbent makespan:
the same optimum with fewer variables; ``cppmodel dat --model priority`` writes them all.

Run it as it stands:  pyomo solve models/priority.py DATA.dat --solver=highs
(``cppmodel dat INSTANCE --model priority`` writes DATA.dat).
"""

import math

import pyomo.environ as pyo

model = pyo.AbstractModel(name="priority_eqs_10_11")

# ---------------------------------------------------------------- sets and parameters
model.K = pyo.Set(doc="UAVs, in launch order")
model.B = pyo.Set(doc="candidate regions: blocks of adjacent rows")
model.R = pyo.Set(doc="rows")
model.W = pyo.Set(initialize=[1, 2], doc="ways of joining G_q and G_v+1: 1 = G_q first, 2 = G_v+1 first")
model.BK = pyo.Set(dimen=2, within=model.B * model.K, initialize=lambda m: [(b, k) for b in m.B for k in m.K],
                   doc="candidate (region, UAV) pairs: all of them unless the data lists fewer")

model.covers = pyo.Param(model.B, model.R, within=pyo.Binary, default=0, doc="region b holds row r")
model.d = pyo.Param(model.K, within=pyo.NonNegativeReals, doc="launch delay t_s ceil(k/O) of UAV k (min)")
model.T_chain = pyo.Param(model.B, model.K, within=pyo.NonNegativeReals, default=0.0,
                          doc="launch -> n_1 -> n_1' -> ... -> n_v -> n_v' (min)")
model.T_Gq = pyo.Param(model.B, model.K, model.W, within=pyo.NonNegativeReals, default=0.0,
                       doc="T(G_q): boustrophedon n_A -> n_B of the rows before the last search row")
model.T_Gv1 = pyo.Param(model.B, model.K, model.W, within=pyo.NonNegativeReals, default=0.0,
                        doc="T(G_v+1): boustrophedon n_A -> n_B of the rows after it")
model.T_link = pyo.Param(model.B, model.K, model.W, within=pyo.NonNegativeReals, default=0.0,
                         doc="the joins of way w: n_v' -> first n_A, first n_B -> second n_A, last -> launch")
model.T_flight = pyo.Param(within=pyo.Any, default=math.inf, doc="flight-time limit per UAV (min), inf: none")

# ---------------------------------------------------------------- variables
model.w = pyo.Var(model.BK, model.W, within=pyo.Binary, doc="UAV k covers region b, joined by way w")
model.T_k = pyo.Var(model.K, within=pyo.NonNegativeReals, doc="time of UAV k (min)")
model.T = pyo.Var(within=pyo.NonNegativeReals, doc="T_sz of the plan: max_k T_k (min)")


def regions_of(m, k):
    """The candidate regions of UAV k."""
    return [b for b in m.B if (b, k) in m.BK]


def flight(m, k):
    """UAV k's flight: eqs 10-11 summed over the region and way it is given."""
    return sum((m.T_chain[b, k] + m.T_Gq[b, k, o] + m.T_Gv1[b, k, o] + m.T_link[b, k, o]) * m.w[b, k, o]
               for b in regions_of(m, k) for o in m.W)


# ---------------------------------------------------------------- objective
model.makespan = pyo.Objective(expr=model.T, sense=pyo.minimize, doc="min max_k T_k")


# ---------------------------------------------------------------- constraints
def eq10_11_time_rule(m, k):
    return m.T_k[k] == flight(m, k) + m.d[k] * sum(m.w[b, k, o] for b in regions_of(m, k) for o in m.W)


model.eq10_11_time = pyo.Constraint(model.K, rule=eq10_11_time_rule,
                                    doc="T_k = T_chain + T(G_q) + T(G_v+1) + T_link(way) + d_k")


def minmax_rule(m, k):
    return m.T >= m.T_k[k]


model.minmax = pyo.Constraint(model.K, rule=minmax_rule, doc="T >= T_k (linearised max)")


def decomposition_rule(m, r):
    terms = [m.w[b, k, o] for (b, k) in m.BK if m.covers[b, r] for o in m.W]
    return sum(terms) == 1 if terms else pyo.Constraint.Infeasible  # no region may hold row r


model.decomposition = pyo.Constraint(model.R, rule=decomposition_rule,
                                     doc="the regions chosen partition the rows")


def one_region_per_uav_rule(m, k):
    return sum(m.w[b, k, o] for b in regions_of(m, k) for o in m.W) <= 1


model.one_region_per_uav = pyo.Constraint(model.K, rule=one_region_per_uav_rule,
                                          doc="each UAV covers at most one region (m <= M)")


def flight_limit_rule(m, k):
    if pyo.value(m.T_flight) == math.inf:
        return pyo.Constraint.Skip
    return flight(m, k) <= m.T_flight


model.flight_limit = pyo.Constraint(model.K, rule=flight_limit_rule, doc="flight time <= T_flight")
