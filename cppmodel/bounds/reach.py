"""The reach bound for parallel rows: how far across the rows a UAV must go, plus the rows it flies.

Split from :mod:`cppmodel.bounds` (whose docstring gives the two facts every bound rests
on); :func:`reach` is its entry point, and its docstring the argument.
"""

from __future__ import annotations

import math

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.sorties import sortie_flights
from cppmodel.routing.split import row_out_and_back


def _parallel_frame(graph: Graph):
    """(u, n, offsets across, lengths) when every row runs along one direction u, else None."""
    R = graph.n_rows
    ends = graph.points[1:].reshape(R, 2, 2)
    u = ends[0, 1] - ends[0, 0]
    u = u / np.linalg.norm(u)
    n = np.array([-u[1], u[0]])
    y = ends @ n
    if np.ptp(y, axis=1).max() > 1e-7 * max(1.0, float(np.abs(y).max())):
        return None
    return u, n, y[:, 0], np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)


def _largest_b(a: float, s_u: float, s_y: float, v: float, wu: float, wn: float) -> float:
    """The largest b >= 0 with ``(s_u a, s_y b)`` in the polar set ``{p : v |p| + p.w <= 1}`` (bisection)."""
    def inside(b: float) -> bool:
        return v * math.hypot(a, b) + s_u * a * wu + s_y * b * wn <= 1.0

    if not inside(0.0):
        return -1.0
    lo, hi = 0.0, 1.0 / max(v - abs(wn), 1e-12)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inside(mid) else (lo, mid)
    return lo


def _wind_rates(v: float, wu: float, wn: float, share: float) -> tuple[float, float, float]:
    """One UAV's (c, beta, gamma): minutes per metre of row, per metre of reach across, per metre out along.

    Along u the wind blows down ``sign(w.u)``; ``f``, ``s``: minutes per metre of row flown
    down and up the wind. The dual vectors ``p = (+-a, +-b)`` of :func:`reach`'s argument
    take ``a_up = share (s - f) / 2`` against the wind, ``a_down = 0``, and the largest
    lateral ``b`` each way that keeps all four sign patterns in the polar set.
    """
    sd = 1.0 if wu >= 0 else -1.0
    cross = math.sqrt(v * v - wn * wn)  # a row's ground speed is |w.u| + cross down the wind
    f, s = 1.0 / (cross + abs(wu)), 1.0 / (cross - abs(wu))
    a_up = share * 0.5 * (s - f)
    coef = {sd: 0.0, -sd: a_up}  # along coefficient by the sign of the move along u
    b = [min(_largest_b(coef[su], su, sy, v, wu, wn) for su in (1.0, -1.0)) for sy in (1.0, -1.0)]
    if min(b) < 0:
        return math.inf, 0.0, 0.0
    return min(0.5 * (f + s), f + a_up), b[0] + b[1], a_up


def _greedy_bound(work: np.ndarray, reach_m: np.ndarray, per_uav: np.ndarray, d: np.ndarray,
                  graph: Graph) -> float:
    """Least T at which the UAVs' sorties, flights sortie_flights(T - d_k) / per_uav_k, cover the work (greedy, bisection).

    Every sortie is a closed flight from the launch point and pays its own reach; a UAV
    without battery swaps flies one sortie of ``min(T - d_k, limit)``.
    """
    order = np.argsort(-reach_m, kind="stable")
    reach_m, work = reach_m[order], work[order]
    cum = np.concatenate([[0.0], np.cumsum(work)])
    R = len(work)

    def covers(T: float) -> bool:
        f = sortie_flights(graph, T - d) / per_uav[:, None]
        done = 0.0
        for b in np.sort(f[f > 0])[::-1]:
            i = min(int(np.searchsorted(cum, done, side="right")) - 1, R - 1)
            if b - reach_m[i] <= 0:
                return False
            done += b - reach_m[i]
            if done >= cum[-1]:
                return True
        return False

    hi = float(d.max() + per_uav.max() * (reach_m.max() + cum[-1])) + 1.0
    for _ in range(64):  # battery swaps take room beyond the flight: widen until covered
        if covers(hi):
            break
        hi *= 2.0
    else:
        return 0.0
    lo = 0.0
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if covers(mid):
            hi = mid
        else:
            lo = mid
    return lo


def reach(graph: Graph, prio=None, shares=(0.0, 0.25, 0.5, 0.75, 1.0)) -> float:
    """Parallel rows: a UAV's reach across the rows and back, plus the rows it flies.

    Let u be the rows' direction, n its normal, y the offset along n; a UAV's flight in
    the wind takes the gauge ``t(D)`` of the disc of ground moves one minute allows
    (radius v around w), so ``t(D) >= p.D`` for every p in its polar set
    ``P = {p : v |p| + p.w <= 1}``. Choose one p per sign pattern of an arc's move,
    ``p = (s_u a_{s_u}, s_y b_{s_y})``, all four in P; then every transit arc costs at
    least ``a_{s_u} |du| + b_{s_y} |dy|``. Rows do not move along n, so the transits of a
    closed route through a row at offset y climb and come back at least ``Y = |y - y_L|``
    each way: ``(b_+ + b_-) Y``. Along u the route is closed too: rows flown down the
    wind (total X_d) beyond those flown up it must be made good by transits against it,
    and when the launch point lies a0 off the span of every row's ends, the legs out and
    home move a0 each way along u. Minimising over how the rows are flown gives
    ``F_k >= c_k L_k + beta_k Y_k + gamma_k a0``, ``c_k = min((f + s)/2, f + a_up)``
    (:func:`_wind_rates`). The same holds for each sortie, a closed flight from the launch
    point too. In metres of row, every UAV alike: a budget ``f / c_k`` per sortie of flight
    f (UAV k's sorties: :func:`~cppmodel.routing.sorties.sortie_flights`, which dominate
    every schedule within the flight limit and battery swaps) and a reach ``mu Y + g a0``,
    ``mu = min_k beta_k / c_k``, ``g = min_k gamma_k / c_k``. Relax to rows divisible
    among sorties: an exchange argument shows that the sortie with the largest budget
    should take the farthest rows and as much of them as it can, and so on (greedy);
    moving budget from a smaller sortie to a larger one never covers less, which is why
    the dominating flights may stand in for any schedule. T is the least value at which the greedy
    covers every row (bisection). The best ``share`` (how much of the up-wind row time
    the along coefficient buys back) on a grid is kept. O(R log R + S log R) per
    bisection step, S sorties. 0 when the rows are not parallel.

    Without wind P is the disc of radius 1/v and the same argument is sharper in metres:
    by Minkowski's inequality the transits of a route with moves ``(along_a, lat_a)`` are
    at least ``sqrt((sum lat_a)^2 + (sum along_a)^2)``, so UAV k flies at least
    ``L_k + sqrt((2 Y_k)^2 + (2 a0)^2)`` metres at its own speed; the reach is still a
    nondecreasing function of the farthest offset alone, which is all the greedy needs.
    """
    frame = _parallel_frame(graph)
    if frame is None:
        return 0.0
    u, n, y, length = frame
    across = np.abs(y - float(graph.points[0] @ n))
    d = np.array([graph.delay(k + 1) for k in range(graph.uavs)])
    along = graph.points[1:] @ u - float(graph.points[0] @ u)
    a0 = max(0.0, float(along.min()), float(-along.max()))
    oab = np.minimum(*row_out_and_back(graph))  # (M, R) minutes
    if not graph.has_wind:  # metres at each UAV's own speed
        c = 1.0 / graph.airspeed
        return _mixed(length, np.hypot(2 * across, 2 * a0), (oab / c[:, None]).min(axis=0), c, d, graph)
    wu, wn = float(np.dot(graph.wind, u)), float(np.dot(graph.wind, n))
    best = 0.0
    for share in shares:
        rates = np.array([_wind_rates(v, wu, wn, share) for v in graph.airspeed.tolist()])
        c, beta, gamma = rates[:, 0], rates[:, 1], rates[:, 2]
        if not np.isfinite(c).all():
            continue
        mu, g = float((beta / c).min()), float((gamma / c).min())
        best = max(best, _mixed(length, mu * across + g * a0, (oab / c[:, None]).min(axis=0), c, d, graph))
    return best


def _mixed(length: np.ndarray, reach_m: np.ndarray, oab_m: np.ndarray, c: np.ndarray, d: np.ndarray,
           graph: Graph, lams=(1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1)) -> float:
    """The greedy bound on a convex mix of the two facts every UAV k obeys.

    ``F_k >= c_k (L_k + max_r reach_r)`` (:func:`reach`) and ``F_k >= c_k max_r oab_r``, the
    closed flight through any one of its rows in metres of row (:func:`out_and_back`);
    so for any lam in [0, 1] ``F_k >= c_k (lam L_k + max_r (lam reach_r + (1 - lam) oab_r))``:
    rows of work ``lam length`` and reach ``lam reach + (1 - lam) oab`` for the greedy. The
    mix matters where the rows' ends lie far along the rows' direction from the launch
    point (combs, bays), which the reach across does not see.
    """
    return max(_greedy_bound(lam * length, lam * reach_m + (1.0 - lam) * oab_m, c, d, graph)
               for lam in lams)
