"""Shared routing kernels: row codes, arc times and neighbour lists, Held-Karp and the
exact DP's partition, the min-max splits (tabulated and linear), targets-first heads,
the paper's domain decomposition (regions, sweeps, block DP) and multi-sortie splits.
``fast``'s local search, which stands on them, is :mod:`cppmodel.search`.
"""
