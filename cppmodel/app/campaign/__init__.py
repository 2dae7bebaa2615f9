"""Benchmark campaigns on Dask (``cppmodel bench``): many instances x fleets x methods x seeds.

- :mod:`.task`: what one run is and the content key of its result;
- :mod:`.worker`: running one task in a child process on a worker (time limit, memory);
- :mod:`.engine`: the campaign: a LocalCluster or a scheduler, results as they come, resume;
- :mod:`.folder`: the campaign folder on disk: task files, manifest, ``results.csv``, the lock;
- :mod:`.grid` and :mod:`.families`: a grid file (``instances/reproduce.toml``'s format and
  more) expanded into tasks, generated instance families;
- :mod:`.summary`: tables and figures from ``results.csv`` (:func:`report`; a module of that
  name would be bound over the function as soon as it is imported); :mod:`.cli`: the command.

The names below are imported on first use (PEP 562): the engine brings Dask and pandas,
which the CLI's other commands should not wait for.
"""

from importlib import import_module

_WHERE = {"CLUSTER_CONFIG": "engine", "assemble": "folder", "read_plan": "folder", "run_campaign": "engine",
          "GENERATORS": "families", "ConvexFamily": "families", "expand_grid": "grid",
          "report": "summary", "summarize": "summary", "COLUMNS": "task", "FAILED": "task", "Task": "task",
          "library": "task", "task_key": "task", "run_task": "worker", "solve_task": "worker"}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value
    return value
