"""Row orders across the area for the block split: by index, and by boustrophedon cells.

Where a line meets a concave area or a hole in several segments, the index order
(line by line, segments left to right) sends a serpentine back and forth across the gap
on every line. A boustrophedon cell decomposition (H. Choset, "Coverage of known spaces:
the boustrophedon cellular decomposition", Autonomous Robots 9, 2000) instead keeps
going along one cell -- a run of segments on consecutive lines, each overlapping the
one before and nothing else -- before it moves to the next. :func:`cell_order` finds
the cells in O(R log R) from the rows alone (rows parallel; their offset across the
area tells the line) and lists them in the order they open.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph


def _frame(graph: Graph) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(offset across, start along, end along) of every row, or None when the rows are not parallel."""
    ends = graph.points[1:].reshape(-1, 2, 2)
    d = ends[:, 1] - ends[:, 0]
    u = d[0] / np.linalg.norm(d[0])
    n = np.array([-u[1], u[0]])
    across = ends @ n
    if np.ptp(across, axis=1).max() > 1e-6 * max(1.0, float(np.abs(across).max())):
        return None
    along = ends @ u
    return across[:, 0], along.min(axis=1), along.max(axis=1)


def cell_order(graph: Graph, tol: float = 0.01) -> list[int] | None:
    """Rows grouped into boustrophedon cells, cells in the order they open (None: rows not parallel).

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    tol : float
        Metres within which two rows' offsets count as one line.

    Returns
    -------
    list of int or None
        A permutation of the rows; None when the rows are not all parallel, or every
        line holds one segment (the index order is then the cell order already).
    """
    frame = _frame(graph)
    if frame is None:
        return None
    off, lo, hi = frame
    order = np.lexsort((lo, off))
    lines: list[list[int]] = []
    for r in order.tolist():
        if lines and abs(off[r] - off[lines[-1][0]]) <= tol:
            lines[-1].append(r)
        else:
            lines.append([r])
    if all(len(line) == 1 for line in lines):
        return None
    cells: list[list[int]] = []
    open_: dict[int, int] = {}  # row on the previous line -> its cell
    prev: list[int] = []
    for line in lines:
        links = {r: [q for q in prev if lo[q] < hi[r] and lo[r] < hi[q]] for r in line}
        back = {q: [r for r in line if q in links[r]] for q in prev}
        now: dict[int, int] = {}
        for r in line:
            q = links[r][0] if len(links[r]) == 1 else None
            if q is not None and len(back[q]) == 1 and q in open_:
                cells[open_[q]].append(r)
                now[r] = open_[q]
            else:
                cells.append([r])
                now[r] = len(cells) - 1
        open_, prev = now, line
    return [r for c in cells for r in c]
