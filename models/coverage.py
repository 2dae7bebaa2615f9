"""Multi-UAV coverage of one region: eqs 3-9 of Zheng et al. (2024), section 2.2.

The base model is Avellar et al. (2015). Node 1 is the launch point; nodes (2, 3),
(4, 5), ..., (N-1, N) are the two turning points of each row, so N = 2R + 1.
X[i, j, k] = 1 when UAV k flies from node i to node j.

    T_k  = sum_ij C_ij / V_ij^k X_ijk + d_k,   d_k = t_s ceil(k/O) sum_j X_1jk   (eq 3)
    min T(G) = max_k T_k, linearised: min T, T >= T_k
    eq 4  sum_k sum_i X_ijk = 1                       j = 2..N   (enter every node once)
    eq 5  sum_i X_ipk - sum_j X_pjk = 0               all p, k   (flow conservation)
    eq 6  u_i - u_j + N sum_k X_ijk <= N - 1          i, j = 2..N (MTZ subtours)
    eq 7  sum_k X_i,i+1,k + sum_k X_i+1,i,k = 1       i = 2, 4, ..., N-1 (row ends paired)
    eq 8  sum_k sum_j X_1jk = m                                  (m UAVs leave node 1)
    eq 9  m <= M

Not written in the paper but needed: each UAV leaves node 1 at most once, no self
loops, and (Avellar) an optional flight-time limit per UAV, its flight without the
delay at most T_flight.

Run it as it stands:  pyomo solve models/coverage.py DATA.dat --solver=highs
(``cppmodel dat INSTANCE`` writes DATA.dat). Edit a constraint here and
``cppmodel solve --method milp`` solves your version.
"""

import math

import pyomo.environ as pyo

model = pyo.AbstractModel(name="coverage_eqs_3_9")

# ---------------------------------------------------------------- sets and parameters
model.N = pyo.Param(within=pyo.PositiveIntegers, doc="number of nodes, 2R + 1 (node 1: launch point)")
model.M = pyo.Param(within=pyo.PositiveIntegers, doc="number of UAVs available")
model.O = pyo.Param(within=pyo.PositiveIntegers, doc="number of operators")
model.t_s = pyo.Param(within=pyo.NonNegativeReals, doc="setup time of one UAV (min)")
model.T_flight = pyo.Param(within=pyo.Any, default=math.inf, doc="flight-time limit per UAV (min), inf: none")

model.V_nodes = pyo.RangeSet(1, model.N, doc="nodes of G")
model.TP = pyo.RangeSet(2, model.N, doc="turning points (every node but the launch point)")
model.K = pyo.RangeSet(1, model.M, doc="UAVs, in launch order")
model.ROWS = pyo.Set(initialize=lambda m: range(2, pyo.value(m.N), 2), doc="i = 2, 4, ..., N-1: row (i, i+1)")

model.C = pyo.Param(model.V_nodes, model.V_nodes, within=pyo.NonNegativeReals, doc="distance C_ij (m)")
model.V = pyo.Param(model.V_nodes, model.V_nodes, model.K, within=pyo.PositiveReals,
                    doc="speed V_ij^k of UAV k from i to j (m/min)")

# ---------------------------------------------------------------- variables
model.X = pyo.Var(model.V_nodes, model.V_nodes, model.K, within=pyo.Binary, doc="UAV k flies i -> j")
model.u = pyo.Var(model.TP, within=pyo.Integers, bounds=lambda m, i: (1, pyo.value(m.N) - 1), doc="MTZ order of node i")
model.m = pyo.Var(within=pyo.NonNegativeIntegers, doc="number of UAVs used")
model.T_k = pyo.Var(model.K, within=pyo.NonNegativeReals, doc="time of UAV k (min)")
model.T = pyo.Var(within=pyo.NonNegativeReals, doc="T(G) = max_k T_k (min)")


def flight(m, k):
    """Flight time of UAV k: sum_ij C_ij / V_ij^k X_ijk."""
    return sum(m.C[i, j] / m.V[i, j, k] * m.X[i, j, k] for i in m.V_nodes for j in m.V_nodes)


def launched(m, k):
    """sum_j X_1jk: 1 when UAV k leaves the launch point."""
    return sum(m.X[1, j, k] for j in m.V_nodes)


# ---------------------------------------------------------------- objective
model.makespan = pyo.Objective(expr=model.T, sense=pyo.minimize, doc="min T(G) = max_k T_k")


# ---------------------------------------------------------------- constraints
def eq3_time_rule(m, k):
    return m.T_k[k] == flight(m, k) + m.t_s * math.ceil(k / m.O) * launched(m, k)


model.eq3_time = pyo.Constraint(model.K, rule=eq3_time_rule, doc="eq 3: T_k = flight + d_k")


def minmax_rule(m, k):
    return m.T >= m.T_k[k]


model.minmax = pyo.Constraint(model.K, rule=minmax_rule, doc="T >= T_k (linearised max)")


def eq4_enter_once_rule(m, j):
    return sum(m.X[i, j, k] for i in m.V_nodes for k in m.K) == 1


model.eq4_enter_once = pyo.Constraint(model.TP, rule=eq4_enter_once_rule, doc="eq 4")


def eq5_flow_rule(m, p, k):
    return sum(m.X[i, p, k] for i in m.V_nodes) - sum(m.X[p, j, k] for j in m.V_nodes) == 0


model.eq5_flow = pyo.Constraint(model.V_nodes, model.K, rule=eq5_flow_rule, doc="eq 5")


def eq6_mtz_rule(m, i, j):
    if i == j:
        return pyo.Constraint.Skip
    return m.u[i] - m.u[j] + m.N * sum(m.X[i, j, k] for k in m.K) <= m.N - 1


model.eq6_mtz = pyo.Constraint(model.TP, model.TP, rule=eq6_mtz_rule, doc="eq 6: MTZ")


def eq7_row_pairing_rule(m, i):
    return sum(m.X[i, i + 1, k] for k in m.K) + sum(m.X[i + 1, i, k] for k in m.K) == 1


model.eq7_row_pairing = pyo.Constraint(model.ROWS, rule=eq7_row_pairing_rule, doc="eq 7")


def eq8_uavs_launched_rule(m):
    return sum(launched(m, k) for k in m.K) == m.m


model.eq8_uavs_launched = pyo.Constraint(rule=eq8_uavs_launched_rule, doc="eq 8")


def eq9_fleet_size_rule(m):
    return m.m <= m.M


model.eq9_fleet_size = pyo.Constraint(rule=eq9_fleet_size_rule, doc="eq 9: m <= M")


def leave_launch_once_rule(m, k):
    return launched(m, k) <= 1


model.leave_launch_once = pyo.Constraint(model.K, rule=leave_launch_once_rule,
                                         doc="unwritten: each UAV leaves node 1 at most once")


def no_self_loops_rule(m, i, k):
    return m.X[i, i, k] == 0


model.no_self_loops = pyo.Constraint(model.V_nodes, model.K, rule=no_self_loops_rule,
                                     doc="unwritten: no arc from a node to itself")


def flight_limit_rule(m, k):
    if pyo.value(m.T_flight) == math.inf:
        return pyo.Constraint.Skip
    return flight(m, k) <= m.T_flight


model.flight_limit = pyo.Constraint(model.K, rule=flight_limit_rule,
                                    doc="Avellar: flight time (without delay) <= T_flight")
