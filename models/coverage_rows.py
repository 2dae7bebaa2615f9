"""Multi-UAV coverage of one region, eqs 3-9 of Zheng et al. (2024), at row level.

The same problem as ``models/coverage.py`` (its optimum is the same number), written so
that a MILP solver can prove it at the paper's size. Nodes are numbered as in
``cppmodel.graph``: 0 is the launch point (the paper's node 1), row r's ends are 2r+1
(start) and 2r+2 (end). Times are symmetric (no wind), so a route is a cycle and only
WHICH legs it flies matters, not their direction: x[i, j, k] = 1 when UAV k flies the
leg between nodes i < j (a launch leg when i = 0), z[r, k] = 1 when it flies row r.

    T_k = sum_r tau_r z_rk + sum_ij tau_ij x_ijk + d_k y_k,  d_k = t_s ceil(k/O)  (eq 3;
          tau_ij = C_ij / V_ij^k in minutes, tau_r that of row r between its own ends)
    min T, T >= T_k                                        (T(G) = max_k T_k)
    eq4_7_row_once      sum_k z_rk = 1: every row, both its ends, flown whole by one UAV
    eq5_turning_point   sum_j x_ijk = z_rk at each end i of row r: the UAV arrives at one
                        end, flies the row, leaves from the other end (eq 5 per UAV)
    eq5_launch_point    sum_i x_0ik = 2 y_k: out and back (y_k = sum_j X_1jk of eq 3)
    eq6_flow_*          a single-commodity flow replaces eq 6's MTZ: R units leave the
                        launch point, each row keeps one, flow runs on flown legs only
    eq8_uavs_launched   sum_k y_k = m;   eq9_fleet_size   m <= M
    flight_limit        (Avellar) each UAV's flight, without the delay, <= T_flight

The ``cut_*`` constraints are valid inequalities: every plan of eqs 3-9 satisfies them, so
they tighten the LP relaxation and leave the optimum alone (cut_parity: a route with an odd
number of rows ends on the other side; cut_count_*: F[k, n] bounds a flight over n rows;
cut_unused: if UAV k stays home, the others need T >= T_lo_without[k]). Their bounds,
computed from the data by the rules below, assume straight legs (triangle inequality) and
stay valid for edits that ADD constraints; an edit that relaxes eqs 3-9 (say, lets a row
be skipped) must delete them too. ``cut_upper`` uses T_upper, by default a bound every
plan meets; cppmodel lowers it to a warm start's makespan only when that plan satisfies
all of the instance's constraints. ``sym_batch`` removes symmetric copies and is valid
only while UAVs k-1 and k of one launch batch (same delay, same times) are
interchangeable: IF YOUR EDIT TELLS THEM APART (e.g. forbids a row to one of them),
DEACTIVATE IT (``instance.sym_batch.deactivate()``) or delete it here. cppmodel does so
itself for a model file of your own (``--model my_rows.py``; the plan's message says so)
unless ``[milp] symmetry = true``; the shipped file keeps it.

Run it as it stands:  pyomo solve models/coverage_rows.py DATA.dat --solver=highs
(``cppmodel dat INSTANCE --model rows`` writes DATA.dat).
"""

import math

import pyomo.environ as pyo

model = pyo.AbstractModel(name="coverage_rows_eqs_3_9")

# ---------------------------------------------------------------- sets and parameters
model.R = pyo.Param(within=pyo.PositiveIntegers, doc="number of rows")
model.M = pyo.Param(within=pyo.PositiveIntegers, doc="number of UAVs available")
model.O = pyo.Param(within=pyo.PositiveIntegers, doc="number of operators")
model.t_s = pyo.Param(within=pyo.NonNegativeReals, doc="setup time of one UAV (min)")
model.T_flight = pyo.Param(within=pyo.Any, default=math.inf, doc="flight-time limit per UAV (min), inf: none")

model.ROWS = pyo.Set(initialize=lambda m: range(pyo.value(m.R)), doc="rows r (cppmodel's row numbers)")
model.K = pyo.RangeSet(1, model.M, doc="UAVs, in launch order")
model.NODES = pyo.Set(initialize=lambda m: range(2 * pyo.value(m.R) + 1),
                      doc="0: launch point; 2r+1, 2r+2: start and end of row r")
model.ENDS = pyo.Set(initialize=lambda m: range(1, 2 * pyo.value(m.R) + 1), doc="turning points (row ends)")
model.PAIRS = pyo.Set(dimen=2, initialize=lambda m: [(i, j) for i in m.NODES for j in m.NODES if i < j],
                      doc="node pairs i < j")
model.LEGS = pyo.Set(within=model.PAIRS, initialize=lambda m: [(i, j) for i, j in m.PAIRS if i == 0 or
                     (i - 1) // 2 != (j - 1) // 2], doc="legs: launch point - end, or ends of two rows")
model.ARCS = pyo.Set(dimen=2, initialize=lambda m: [a for i, j in m.LEGS for a in ((i, j), (j, i)) if a[1] != 0],
                     doc="legs in either direction, none into the launch point (eq 6's flow)")
model.ROW_PAIRS = pyo.Set(dimen=2, initialize=lambda m: [(r, s) for r in m.ROWS for s in m.ROWS if r < s],
                          doc="rows r < s")
model.COUNTS = pyo.RangeSet(1, model.R, doc="row counts n = 1..R")

model.tau = pyo.Param(model.PAIRS, model.K, within=pyo.NonNegativeReals,
                      doc="flight time C_ij / V_ij^k of UAV k between nodes i < j (min), both ways")


def row_of(i):
    """The row whose end node i is."""
    return (i - 1) // 2


def t(m, i, j, k):
    """tau between nodes i and j in either order (0 from a node to itself)."""
    return 0.0 if i == j else m.tau[min(i, j), max(i, j), k]


def side_rule(m, i):
    """0 for the end on row 0's start side: the end nearer to row 0's start than its partner."""
    a, b = 2 * row_of(i) + 1, 2 * row_of(i) + 2
    aligned = t(m, a, 1, 1) + t(m, b, 2, 1) <= t(m, a, 2, 1) + t(m, b, 1, 1)
    return (i + 1) % 2 if aligned else i % 2


def out_and_back(m, r, k):
    """UAV k's flight over row r alone: launch point -> one end -> other end -> back."""
    return t(m, 0, 2 * r + 1, k) + t(m, 2 * r + 1, 2 * r + 2, k) + t(m, 2 * r + 2, 0, k)


def flight_bound(m, k, n):
    """A lower bound on UAV k's flight over any n rows (the rows, n + 1 legs, parity)."""
    if n == 1:
        return min(out_and_back(m, r, k) for r in m.ROWS)
    rows = sum(sorted(t(m, 2 * r + 1, 2 * r + 2, k) for r in m.ROWS)[:n])
    launch = sorted(t(m, 0, i, k) for i in m.ENDS)
    hop = min(t(m, i, j, k) for i, j in m.LEGS if i > 0)
    legs = launch[0] + launch[1] + (n - 1) * hop
    if n % 2 == 1:  # an odd route crosses sides once more (see cut_parity)
        cross = min((t(m, i, j, k) for i, j in m.LEGS if i > 0 and m.side[i] != m.side[j]), default=math.inf)
        sides = sum(min(t(m, 0, i, k) for i in m.ENDS if m.side[i] == c) for c in (0, 1))
        legs = min(launch[0] + launch[1] + (n - 2) * hop + cross, sides + (n - 1) * hop)
    return rows + legs


def lower_bound(m, uavs):
    """A lower bound on T when only ``uavs`` fly: farthest row, and row counts that fit."""
    if not uavs:
        return math.inf
    far = max(min(m.d[k] + m.OB[r, k] for k in uavs) for r in m.ROWS)
    R = pyo.value(m.R)

    def fits(tau):  # can the UAVs share out R rows with every d_k + F[k, n_k] <= tau?
        reach = {0}
        for k in uavs:
            ok = [0] + [n for n in m.COUNTS if m.d[k] + m.F[k, n] <= tau + 1e-9]
            reach = {a + n for a in reach for n in ok if a + n <= R}
        return R in reach

    cand = sorted({m.d[k] + m.F[k, n] for k in uavs for n in m.COUNTS})
    lo, hi = 0, len(cand) - 1  # fits(cand[-1]) holds: every UAV may take any count
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if fits(cand[mid]) else (mid + 1, hi)
    return max(far, cand[lo])


model.d = pyo.Param(model.K, initialize=lambda m, k: m.t_s * math.ceil(k / m.O),
                    doc="eq 3's delay d_k of a used UAV (min)")
model.side = pyo.Param(model.ENDS, initialize=side_rule,
                       doc="side of end i (0: row 0's start side); any one-end-per-side labelling is exact")
model.OB = pyo.Param(model.ROWS, model.K, initialize=out_and_back, doc="flight of row r alone, out and back (min)")
model.F = pyo.Param(model.K, model.COUNTS, initialize=flight_bound, doc="lower bound on a flight over n rows (min)")
model.T_lo = pyo.Param(initialize=lambda m: lower_bound(m, list(m.K)), doc="lower bound on T (min)")
model.T_lo_without = pyo.Param(model.K, initialize=lambda m, k: lower_bound(m, [j for j in m.K if j != k]),
                               doc="lower bound on T when UAV k is not used (min)")
model.T_upper = pyo.Param(mutable=True, within=pyo.Reals, initialize=lambda m: max(m.d.values()) + sum(
    max(t(m, 2 * r + 1, 2 * r + 2, k) for k in m.K) for r in m.ROWS) + (m.R + 1) * max(m.tau.values()),
    doc="upper bound on T (min): by default one every plan meets; or a plan's makespan")
model.TWINS = pyo.Set(within=model.K, initialize=lambda m: [k for k in m.K if k > 1 and m.d[k] == m.d[k - 1] and all(
    m.tau[p, k] == m.tau[p, k - 1] for p in m.PAIRS)], doc="UAVs k with the same delay and times as UAV k-1")

# ---------------------------------------------------------------- variables
model.x = pyo.Var(model.LEGS, model.K, within=pyo.Binary, doc="UAV k flies the leg between nodes i and j")
model.z = pyo.Var(model.ROWS, model.K, within=pyo.Binary, doc="UAV k flies row r (eq 7)")
model.y = pyo.Var(model.K, within=pyo.Binary, doc="UAV k is launched: sum_j X_1jk of eq 3")
model.u = pyo.Var(model.K, model.COUNTS, within=pyo.Binary, doc="UAV k flies at least n rows")
model.g = pyo.Var(model.ARCS, within=pyo.NonNegativeReals, doc="flow from the launch point along arc i -> j (eq 6)")
model.m = pyo.Var(within=pyo.NonNegativeIntegers, doc="number of UAVs used")
model.T_k = pyo.Var(model.K, within=pyo.NonNegativeReals, doc="time of UAV k (min)")
model.T = pyo.Var(within=pyo.NonNegativeReals, doc="T(G) = max_k T_k (min)")


def flight(m, k):
    """Flight time of UAV k: its rows and its legs."""
    return (sum(t(m, 2 * r + 1, 2 * r + 2, k) * m.z[r, k] for r in m.ROWS)
            + sum(m.tau[i, j, k] * m.x[i, j, k] for i, j in m.LEGS))


def legs_at(m, i):
    """The legs that touch node i."""
    return [(a, b) for a, b in m.LEGS if i in (a, b)]


# ---------------------------------------------------------------- objective
model.makespan = pyo.Objective(expr=model.T, sense=pyo.minimize, doc="min T(G) = max_k T_k")

# ---------------------------------------------------------------- constraints: eqs 3-9
model.eq3_time = pyo.Constraint(model.K, rule=lambda m, k: m.T_k[k] == flight(m, k) + m.d[k] * m.y[k],
                                doc="eq 3: T_k = flight + d_k")
model.minmax = pyo.Constraint(model.K, rule=lambda m, k: m.T >= m.T_k[k], doc="T >= T_k (linearised max)")
model.eq4_7_row_once = pyo.Constraint(model.ROWS, rule=lambda m, r: sum(m.z[r, k] for k in m.K) == 1,
                                      doc="eqs 4, 7: every row flown once, whole, by one UAV")
model.eq5_turning_point = pyo.Constraint(model.ENDS, model.K, rule=lambda m, i, k: sum(
    m.x[e, k] for e in legs_at(m, i)) == m.z[row_of(i), k], doc="eq 5: one leg at each end of a UAV's row")
model.eq5_launch_point = pyo.Constraint(model.K, rule=lambda m, k: sum(m.x[0, i, k] for i in m.ENDS) == 2 * m.y[k],
                                        doc="eq 5 at node 1: a launched UAV leaves and returns once")
model.eq6_flow_source = pyo.Constraint(rule=lambda m: sum(m.g[0, i] for i in m.ENDS) == m.R,
                                       doc="eq 6: R units of flow leave the launch point")


def eq6_flow_balance_rule(m, r):
    ends = (2 * r + 1, 2 * r + 2)
    return (sum(m.g[a, b] for a, b in m.ARCS if b in ends and a not in ends)
            - sum(m.g[a, b] for a, b in m.ARCS if a in ends and b not in ends) == 1)


model.eq6_flow_balance = pyo.Constraint(model.ROWS, rule=eq6_flow_balance_rule, doc="eq 6: each row keeps one unit")


def eq6_flow_capacity_rule(m, i, j):
    used = sum(m.x[i, j, k] for k in m.K)
    if i == 0:
        return m.g[0, j] <= m.R * used
    return m.g[i, j] + m.g[j, i] <= (m.R - 1) * used


model.eq6_flow_capacity = pyo.Constraint(model.LEGS, rule=eq6_flow_capacity_rule,
                                         doc="eq 6: flow only on flown legs (no loop avoids the launch point)")
model.eq8_uavs_launched = pyo.Constraint(rule=lambda m: sum(m.y[k] for k in m.K) == m.m, doc="eq 8")
model.eq9_fleet_size = pyo.Constraint(rule=lambda m: m.m <= m.M, doc="eq 9: m <= M")


def flight_limit_rule(m, k):
    if pyo.value(m.T_flight) == math.inf:
        return pyo.Constraint.Skip
    return flight(m, k) <= m.T_flight * m.y[k]


model.flight_limit = pyo.Constraint(model.K, rule=flight_limit_rule, doc="Avellar: flight (without delay) <= T_flight")

# ---------------------------------------------------------------- valid inequalities
model.cut_launched = pyo.Constraint(model.ROWS, model.K, rule=lambda m, r, k: m.z[r, k] <= m.y[k],
                                    doc="a UAV that flies a row is launched")
model.cut_flow_used = pyo.Constraint(model.LEGS, rule=lambda m, i, j: pyo.Constraint.Skip if i == 0 else
                                     m.g[i, j] + m.g[j, i] >= sum(m.x[i, j, k] for k in m.K),
                                     doc="a flown leg between rows carries flow (the rows after it)")
model.cut_pair = pyo.Constraint(model.ROW_PAIRS, model.K, [0, 1], rule=lambda m, r, s, k, w: sum(
    m.x[min(i, j), max(i, j), k] for i in (2 * r + 1, 2 * r + 2) for j in (2 * s + 1, 2 * s + 2))
    <= m.z[(r, s)[w], k], doc="two rows do not form a loop of their own")
model.cut_count_order = pyo.Constraint(model.K, model.COUNTS, rule=lambda m, k, n: pyo.Constraint.Skip if n == 1
                                       else m.u[k, n] <= m.u[k, n - 1], doc="u[k, n] = 1: n or more rows")
model.cut_count_rows = pyo.Constraint(model.K, rule=lambda m, k: sum(m.u[k, n] for n in m.COUNTS) == sum(
    m.z[r, k] for r in m.ROWS), doc="sum_n u[k, n] is UAV k's row count")
model.cut_count_launch = pyo.Constraint(model.K, rule=lambda m, k: m.u[k, 1] == m.y[k], doc="used = one row or more")
model.cut_count_flight = pyo.Constraint(model.K, rule=lambda m, k: flight(m, k) >= sum(
    (m.F[k, n] - (m.F[k, n - 1] if n > 1 else 0)) * m.u[k, n] for n in m.COUNTS), doc="flight >= F[k, count]")


def odd(m, k):
    """1 when UAV k flies an odd number of rows (u alternates)."""
    return sum((-1) ** (n + 1) * m.u[k, n] for n in m.COUNTS)


model.cut_parity = pyo.Constraint(model.K, [0, 1], rule=lambda m, k, c: sum(
    m.x[i, j, k] for i, j in m.LEGS if (i == 0 and m.side[j] == c) or (i > 0 and m.side[i] != m.side[j]))
    >= odd(m, k), doc="an odd route crosses sides or lands on side c: sum of such legs = row count mod 2")
model.cut_odd_total = pyo.Constraint(rule=lambda m: sum(odd(m, k) for k in m.K) >= 1 if pyo.value(m.R) % 2
                                     else pyo.Constraint.Skip, doc="an odd number of rows needs an odd route")
model.cut_far = pyo.Constraint(model.ROWS, rule=lambda m, r: m.T >= sum((m.d[k] + m.OB[r, k]) * m.z[r, k] for k in m.K),
                               doc="T >= delay + out-and-back of each row's UAV")
model.cut_lower = pyo.Constraint(rule=lambda m: m.T >= m.T_lo, doc="T >= T_lo")
model.cut_unused = pyo.Constraint(model.K, rule=lambda m, k: m.T >= m.T_k[k] + min(m.T_lo_without[k], m.T_upper.value)
                                  * (1 - m.y[k]), doc="T >= T_k, and T >= T_lo_without[k] if UAV k stays home")
model.cut_upper = pyo.Constraint(model.K, rule=lambda m, k: flight(m, k) <= (m.T_upper - m.d[k]) * m.y[k],
                                 doc="a launched UAV's flight <= T_upper - d_k")
model.sym_batch = pyo.Constraint(model.TWINS, model.ROWS, rule=lambda m, k, r: m.z[r, k] <= sum(
    m.z[s, k - 1] for s in m.ROWS if s < r), doc="batch twins: UAV k-1's first row comes before UAV k's")
