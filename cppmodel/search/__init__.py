"""``fast``'s local search on the min-max objective, for areas of 20 to 10,000 rows.

One plan, :class:`~cppmodel.search.routes.Routes` (every UAV's row codes with their
prefix sums, times on demand), improved by moves that the geometry proposes:

- :mod:`.engine`: :class:`~cppmodel.search.engine.Search`, the loop and its budget;
- :mod:`.routes`, :mod:`.moves`: the plan and the relocations, exchanges and 2-opt
  moves on it, each evaluated in O(1) from prefix sums;
- :mod:`.descent`: first-improvement descent over each row's nearest rows;
- :mod:`.lns`: ruin and recreate; :mod:`.balance`: the critical route against all;
- :mod:`.blocks`, :mod:`.resplit`, :mod:`.window`, :mod:`.order`: re-splitting the
  rows, in one order along the area or in neighbouring pairs with folded serpentines;
- :mod:`.owners`: which UAVs may own a target row (targets first).

The shared kernels it stands on (row codes, arc times, neighbour lists, the split) are
in :mod:`cppmodel.routing`.
"""
