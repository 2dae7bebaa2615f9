"""The ``cppmodel`` command line: rows, solve, evaluate, dat, export, methods, reproduce, init, bench.

Thin by design: this module names the flags; :mod:`cppmodel.app.commands` calls the
library, prints a summary (or exactly one JSON object with ``--json``) and writes files
whole or not at all. Bad input of any kind is one sentence on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from cppmodel.app import commands
from cppmodel.errors import InputError, PlanError, PlanRejected

EXIT_INPUT = 2
FORMATS = ("qgc", "wpl", "kml", "geojson")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors: also one sentence, exit 2
        self.exit(EXIT_INPUT, f"cppmodel: {message}.\n")


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"a seed is a non-negative integer, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The whole command line: one sub-parser per command."""
    p = _Parser(prog="cppmodel", description="Multi-UAV search coverage with priority targets (Zheng et al. 2024).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_rows, _solve, _evaluate, _dat, _export, _methods, _reproduce):
        add(sub)
    from cppmodel.app.campaign.cli import add_bench_parser
    from cppmodel.app.init import add_init_parser

    add_init_parser(sub)
    add_bench_parser(sub)
    return p


def _rows(sub) -> None:
    r = sub.add_parser("rows", help="rows and turning points of an instance (section 2.1)")
    r.add_argument("instance")
    r.add_argument("--json", action="store_true", help="one JSON object on stdout")
    r.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    r.set_defaults(func=commands.cmd_rows)


def _solve(sub) -> None:
    from cppmodel.methods.registry import NAMES

    s = sub.add_parser("solve", help="plan an instance")
    s.add_argument("instance")
    s.add_argument("--uavs", type=int, help="M, overrides fleet.uavs")
    s.add_argument("--operators", type=int, help="O, overrides fleet.operators")
    s.add_argument("--method", default="auto", choices=NAMES,
                   help="see `cppmodel methods`; auto: exact where it fits, else fast")
    s.add_argument("--config", help="TOML config (solver, options, method parameters)")
    s.add_argument("--solver", help="solver name, overrides solver.name")
    s.add_argument("--time-limit", type=float,
                   help="seconds for the call: the row choice (half at most), then whichever method runs "
                        "(overrides solver.time_limit_s and the methods' limits)")
    s.add_argument("--iterations", type=int, help="iterations for seeded methods (overrides their config)")
    s.add_argument("--seed", type=_seed, help="seed for the seeded methods (a non-negative integer; default 0)")
    s.add_argument("--model", help="model for --method milp: a name in models/ or a .py file (default coverage)")
    s.add_argument("--json", action="store_true", help="one JSON object on stdout")
    s.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    s.add_argument("--out", help="folder for the plan JSON, the turning-point CSV, the HTML map and --export's "
                                  "missions (without it, --export writes into the current folder)")
    s.add_argument("--figure", action="store_true", help="also draw the plan as DIR/<instance>_<method>.png (with --out)")
    s.add_argument("--export", choices=FORMATS, help="also export the mission")
    s.add_argument("--origin", help="LON,LAT of a metric instance's (0, 0), for --export")
    s.add_argument("--altitude", type=float, help="flight altitude in metres for --export (default: the instance's)")
    s.set_defaults(func=commands.cmd_solve)


def _evaluate(sub) -> None:
    e = sub.add_parser("evaluate", help="time and check a given plan")
    e.add_argument("instance")
    e.add_argument("plan")
    e.add_argument("--operators", type=int)
    e.add_argument("--tolerance", type=float, default=5.0, help="metres for matching turning points to rows")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=commands.cmd_evaluate)


def _dat(sub) -> None:
    d = sub.add_parser("dat", help="write the Pyomo .dat file of an instance for a model in models/")
    d.add_argument("instance")
    d.add_argument("--model", default="coverage", choices=("coverage", "priority", "rows", "coverage_rows",
                                                            "priority_rows"),
                   help="the model's name in models/, as solve --model takes it: coverage (eqs 3-9 as printed), "
                        "coverage_rows (or rows), priority, priority_rows (targets first)")
    d.add_argument("--config", help="TOML config (target rule, targets per UAV) for --model priority")
    d.add_argument("--uavs", type=int)
    d.add_argument("--operators", type=int)
    d.add_argument("-o", "--output")
    d.set_defaults(func=commands.cmd_dat)


def _export(sub) -> None:
    x = sub.add_parser("export", help="export a plan JSON to ground-station and map formats")
    x.add_argument("plan")
    x.add_argument("--format", required=True, choices=FORMATS)
    x.add_argument("--out", required=True)
    x.add_argument("--origin", help="LON,LAT of a metric plan's (0, 0)")
    x.add_argument("--altitude", type=float, help="flight altitude in metres (default: the plan's)")
    x.set_defaults(func=commands.cmd_export)


def _methods(sub) -> None:
    mt = sub.add_parser("methods", help="every method, its kind and its parameters")
    mt.add_argument("--json", action="store_true", help="one JSON array on stdout")
    mt.set_defaults(func=commands.cmd_methods)


def _reproduce(sub) -> None:
    q = sub.add_parser("reproduce", help="the paper's experiments: tables, CSV and figures")
    q.add_argument("--out", default="results")
    q.add_argument("--config", help="TOML config (solver and method parameters)")
    q.add_argument("--grid", help="TOML experiment grid (default: instances/reproduce.toml of the checkout)")
    q.add_argument("--seed", type=_seed, help="overrides the grid's seeds")
    q.add_argument("--quiet", action="store_true")
    q.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: one per core)")
    q.add_argument("--scheduler", help="a running Dask scheduler (tcp://host:8786) instead of a local cluster")
    q.add_argument("--timeout", type=float, help="seconds one run may take before it is stopped")
    q.set_defaults(func=commands.cmd_reproduce)


POINT_FLAGS = ("--launch", "--origin")  # take "X,Y", which may start with a minus sign


def _glue_points(argv: list[str]) -> list[str]:
    """``--origin -70.6,-33.4`` as ``--origin=-70.6,-33.4``: argparse reads an argument that starts
    with '-' and is no plain negative number as a flag (west and south are negative)."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in POINT_FLAGS and i + 1 < len(argv) and argv[i + 1].startswith("-") and "," in argv[i + 1]:
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, a batch system's stop), raised in the main thread as Ctrl-C is, so that the
    same clean stop follows (a campaign's cluster closed, nothing half-written); exit 143."""


def _terminated(signum, frame) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(_glue_points(sys.argv[1:] if argv is None else list(argv)))
    on_main = threading.current_thread() is threading.main_thread()
    before = signal.signal(signal.SIGTERM, _terminated) if on_main else None
    try:
        return _run(args)
    finally:
        if on_main:
            signal.signal(signal.SIGTERM, before)


def _run(args: argparse.Namespace) -> int:
    try:
        return args.func(args)
    except InputError as exc:
        print(f"cppmodel: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except PlanRejected as exc:
        print(f"cppmodel: {exc}", file=sys.stderr)
        return 1
    except PlanError as exc:
        print(f"cppmodel: internal error, a plan failed the checker: {exc}", file=sys.stderr)
        return 3
    except Terminated:
        print("cppmodel: terminated (SIGTERM).", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("cppmodel: interrupted (Ctrl-C).", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. piped into head
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
