"""``cppmodel bench GRID.toml --out DIR`` and ``cppmodel bench report DIR``.

The engine (Dask) and the report (pandas) are imported when ``bench`` runs, not when
the CLI starts: every other command would otherwise pay about 0.3 s for them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cppmodel.app.campaign.task import FAILED
from cppmodel.errors import InputError


def add_bench_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``bench GRID.toml --out DIR ...`` and ``bench report DIR`` to a CLI's subcommands."""
    b = subparsers.add_parser("bench", help="benchmark campaigns on Dask, resumable; 'bench report DIR': tables",
                              description="'cppmodel bench GRID.toml --out DIR' runs the grid's tasks not yet "
                                          "finished in DIR; 'cppmodel bench report DIR' writes its tables and figure.")
    b.add_argument("grid", metavar="GRID.toml|report", help="the grid file, or 'report' and a campaign folder")
    b.add_argument("dir", nargs="?", metavar="DIR", help="after 'report': the campaign folder")
    b.add_argument("--out", metavar="DIR", help="the campaign folder: created, or resumed")
    b.add_argument("--workers", type=int, metavar="N", help="processes of the local cluster (default: one per core)")
    b.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786) instead")
    b.add_argument("--timeout", type=float, metavar="S", help="seconds a task may run before it is killed")
    b.add_argument("--config", help="one TOML config for every task, instead of the grid's configs")
    b.add_argument("--seed", type=int, help="one seed for the stochastic methods, instead of the grid's seeds")
    b.add_argument("--retry", action="append", default=[], choices=FAILED, metavar="STATUS",
                   help="run again the tasks that ended with this status (error, timeout, killed); repeatable")
    b.add_argument("--quiet", action="store_true", help="no progress on stderr, no summary on stdout")
    b.set_defaults(func=cmd_bench)
    return b


def cmd_bench(args: argparse.Namespace) -> int:
    """``cppmodel bench``: run a campaign (then report on it), or only report."""
    from cppmodel.app.campaign.engine import check_flags, run_campaign
    from cppmodel.app.campaign.summary import report
    from cppmodel.app.io import check_output_dir

    if args.grid == "report":
        if args.dir is None:
            raise InputError("bench report needs the campaign folder: cppmodel bench report DIR.")
        print("\n".join(str(p) for p in report(args.dir)))
        return 0
    if args.dir is not None or args.out is None:
        raise InputError("bench takes one grid file and --out DIR (the campaign folder, created or resumed).")
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed must be a non-negative integer, got {args.seed}.")
    check_output_dir(args.out, "--out")
    check_flags(args.workers, args.timeout, tuple(args.retry))
    tasks = _expanded(args)
    frame = run_campaign(tasks, args.out, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet,
                         timeout_s=args.timeout, retry=tuple(args.retry))
    paths = report(args.out)
    if not args.quiet:
        print(Path(paths[1]).read_text(encoding="utf-8") + "\n".join(str(p) for p in paths))
    return 1 if frame.attrs.get("lost") or frame.status.isin(FAILED).any() else 0


def _expanded(args: argparse.Namespace) -> list:
    """The grid's tasks; a bad grid leaves no campaign folder behind where there was none (its
    ``[[families]]`` write their instances into it as they are expanded)."""
    import shutil

    from cppmodel.app.campaign.grid import expand_grid

    out = Path(args.out)
    existed = out.exists()
    try:
        return expand_grid(args.grid, out, config=args.config, seeds=None if args.seed is None else [args.seed])
    except InputError:
        if not existed and out.is_dir():
            shutil.rmtree(out)
        raise
