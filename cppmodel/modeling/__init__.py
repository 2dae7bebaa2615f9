"""The bridge between the Pyomo models of ``models/`` and the rest of cppmodel.

- :mod:`.solvers`: one call for any solver Pyomo knows (HiGHS through highspy by
  default, in a thread that Ctrl-C stops), its options checked at config load, and
  what came back (status, bound, gap, time);
- :mod:`.arcmodel`: the printed model's glue (eqs 3-9): its warm start and the routes
  read back from ``x``;
- :mod:`.rowmodel`: the row models' data (``coverage_rows``, ``priority_rows``), warm
  start and cutoff, and their routes read back.

``cppmodel.datfile`` writes the same data as ``.dat`` files for ``pyomo solve``.
"""
