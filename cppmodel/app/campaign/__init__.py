"""Benchmark campaigns on Dask (``cppmodel bench``): many instances x fleets x methods x seeds.

- :mod:`.task`: what one run is and the content key of its result;
- :mod:`.worker`: running one task in a child process on a worker (time limit, memory);
- :mod:`.engine`: the campaign: a LocalCluster or a scheduler, results as they come, resume;
- :mod:`.grid` and :mod:`.families`: a grid file (``instances/reproduce.toml``'s format and
  more) expanded into tasks, generated instance families;
- :mod:`.report`: tables and figures from ``results.csv``; :mod:`.cli`: the command.
"""

from cppmodel.app.campaign.engine import CLUSTER_CONFIG, assemble, read_plan, run_campaign
from cppmodel.app.campaign.families import GENERATORS, ConvexFamily
from cppmodel.app.campaign.grid import expand_grid
from cppmodel.app.campaign.report import report, summarize
from cppmodel.app.campaign.task import COLUMNS, FAILED, Task, library, task_key
from cppmodel.app.campaign.worker import run_task, solve_task

__all__ = ["CLUSTER_CONFIG", "COLUMNS", "FAILED", "GENERATORS", "ConvexFamily", "Task", "assemble", "expand_grid",
           "library", "read_plan", "report", "run_campaign", "run_task", "solve_task", "summarize", "task_key"]
