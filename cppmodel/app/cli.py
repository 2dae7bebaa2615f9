"""The ``cppmodel`` command: rows, solve, evaluate, dat, export, methods, reproduce.

Thin by design: each subcommand parses flags, calls the library, prints a summary (or
exactly one JSON object with ``--json``) and writes files whole or not at all. Bad input
of any kind is one sentence on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cppmodel.errors import InputError, PlanError

EXIT_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors: also one sentence, exit 2
        self.exit(EXIT_INPUT, f"cppmodel: {message}.\n")


def _load(args):
    from cppmodel.area.reader import load_instance

    inst = load_instance(args.instance)
    if getattr(args, "uavs", None) is not None or getattr(args, "operators", None) is not None:
        inst = inst.with_fleet(getattr(args, "uavs", None), getattr(args, "operators", None))
    return inst


def _print_json(obj) -> None:
    sys.stdout.write(json.dumps(obj, indent=2) + "\n")


def cmd_rows(args) -> int:
    from cppmodel.area.geometry import area_polygon, covered_fraction, generate_rows

    inst = _load(args)
    s = generate_rows(inst)
    rows = [{"start": a, "end": b, **({"label": r.label} if r.label else {})}
            for r, (a, b) in ((r, inst.to_output([r.start, r.end])) for r in s.rows)]
    if args.json:
        _print_json({**s.to_dict(), "rows": rows})
        return 0
    print(f"{inst.name}  ({inst.path})")
    print(f"sweep angle {s.sweep_angle_deg:.4f} deg   h_min {s.h_min_m:.3f} m   N_l {s.n_rows}   "
          f"d_l {s.spacing_m:.3f} m   footprint {'-' if s.footprint_m is None else f'{s.footprint_m:.3f}'} m"
          + (f"   {len(s.rows)} segments" if len(s.rows) != s.n_rows else ""))
    if inst.polygon is not None and s.footprint_m:
        print(f"covered fraction of the area: {covered_fraction(area_polygon(inst), s.rows, s.footprint_m):.4f}")
    nd = 7 if inst.crs is not None else 2  # lon/lat needs decimals
    w = nd + 6
    print(f"{'row':>4} {'start x':>{w}} {'start y':>{w}} {'end x':>{w}} {'end y':>{w}} {'length m':>9}  label")
    for i, (r, row) in enumerate(zip(rows, s.rows)):
        print(f"{i:>4} {r['start'][0]:>{w}.{nd}f} {r['start'][1]:>{w}.{nd}f} {r['end'][0]:>{w}.{nd}f} "
              f"{r['end'][1]:>{w}.{nd}f} {row.length:>9.2f}  {row.label or ''}")
    return 0


def cmd_solve(args) -> int:
    from cppmodel.app.io import write_csv, write_json
    from cppmodel.app.report import plan_dict, summary, turning_points
    from cppmodel.budget import Budget
    from cppmodel.methods import registry
    from cppmodel.pipeline import load_config, run

    cfg = load_config(args.config).with_solver_name(args.solver)
    origin = _origin(args.origin)  # flags first: fail before solving
    Budget(args.time_limit)  # a bad --time-limit fails here, before any work
    if registry.get(args.method).uses_solver or args.solver or args.config:
        from cppmodel.solvers import check_solver

        check_solver(cfg.solver, flag="--solver" if args.solver else "solver.name")  # before any model
    inst = _load(args)
    result = run(inst, args.method, cfg, seed=args.seed, model=args.model, time_limit_s=args.time_limit)
    d = plan_dict(result)
    stem = f"{Path(inst.path).stem}_{args.method}"
    if args.out:
        out = Path(args.out)
        write_json(out / f"{stem}.json", d)
        write_csv(out / f"{stem}_turning_points.csv", turning_points(result))
    if args.export and result.plan.has_routes:
        from cppmodel.app.export import export_plan

        export_plan(d, args.export, args.out or ".", origin=origin, plan_name=stem)
    if args.json:
        _print_json(d)
    else:
        print(summary(result))
    return 0 if result.plan.has_routes else 1


def cmd_evaluate(args) -> int:
    from cppmodel.plans.evaluate import evaluate, read_plan

    inst = _load(args)
    rep = evaluate(inst, read_plan(args.plan), operators=args.operators, tolerance_m=args.tolerance)
    if args.json:
        _print_json(rep)
    else:
        print(f"{rep['instance']}: {len(rep['uavs'])} UAVs, {rep['operators']} operator(s)   "
              f"makespan {rep['makespan_min']:.4f} min   {'valid' if rep['valid'] else 'NOT VALID'}")
        for u in rep["uavs"]:
            print(f"  UAV {u['uav']}: delay {u['launch_delay_min']:.3f}  flight {u['flight_min']:.4f}  "
                  f"time {u['time_min']:.4f}  rows {u['rows']}")
        for n in rep["notes"]:
            print(f"  note: {n}")
        for p in rep["problems"]:
            print(f"  problem: {p}")
    return 0 if rep["valid"] else 1


def cmd_dat(args) -> int:
    from cppmodel.app.io import write_text
    from cppmodel.area.geometry import generate_rows
    from cppmodel.datfile import dat_text
    from cppmodel.pipeline import graph_of, load_config

    inst = _load(args)
    rows = generate_rows(inst).rows
    graph = graph_of(inst, rows)
    if args.model == "priority":
        from cppmodel.methods.priority import decomposition_data
        from cppmodel.methods.registry import get, params_for
        from cppmodel.pipeline import target_rule
        from cppmodel.plans.targets import priority_rows

        cfg = load_config(args.config)
        prio = priority_rows(inst, rows, target_rule(inst, cfg), cfg.max_targets_per_uav)
        data, _ = decomposition_data(graph, prio, params_for(get("priority"), cfg).max_rows)
        text = dat_text(data, f"cppmodel decomposition data for models/priority.py: {inst.name}")
    else:
        text = graph.to_dat()
    if args.output:
        write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"a seed is a non-negative integer, got {v}")
    return v


def _origin(text: str | None):
    if text is None:
        return None
    try:
        lon, lat = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--origin must be LON,LAT (two numbers), got {text!r}.") from None
    return lon, lat


def cmd_export(args) -> int:
    from cppmodel.plans.evaluate import read_plan
    from cppmodel.app.export import export_plan

    paths = export_plan(read_plan(args.plan), args.format, args.out, origin=_origin(args.origin),
                        altitude_m=args.altitude)
    for p in paths:
        print(p)
    return 0


def cmd_reproduce(args) -> int:
    from cppmodel.app.reproduce import reproduce

    return reproduce(out=args.out, config=args.config, seed=args.seed, grid=args.grid,
                     quiet=args.quiet)


def cmd_methods(args) -> int:
    from cppmodel.methods.registry import describe

    ms = describe()
    if args.json:
        _print_json(ms)
        return 0
    for m in ms:
        flags = ", ".join(f for f, on in (("needs targets", m["needs_targets"]), ("seeded", m["stochastic"]),
                                          ("MILP solver", m["uses_solver"])) if on)
        print(f"{m['name']:<15} {m['kind']:<9} {m['summary']}" + (f" [{flags}]" if flags else ""))
        for p in m["params"]:
            print(f"{'':<16}[{m['section']}] {p['name']} = {p['default']!r}: {p['doc']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from cppmodel.methods.registry import NAMES as METHODS

    p = _Parser(prog="cppmodel", description="Multi-UAV search coverage with priority targets (Zheng et al. 2024).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("rows", help="rows and turning points of an instance (section 2.1)")
    r.add_argument("instance")
    r.add_argument("--json", action="store_true", help="one JSON object on stdout")
    r.set_defaults(func=cmd_rows)

    s = sub.add_parser("solve", help="plan an instance")
    s.add_argument("instance")
    s.add_argument("--uavs", type=int, help="M, overrides fleet.uavs")
    s.add_argument("--operators", type=int, help="O, overrides fleet.operators")
    s.add_argument("--method", default="exact", choices=METHODS)
    s.add_argument("--config", help="TOML config (solver, options, method parameters)")
    s.add_argument("--solver", help="solver name, overrides solver.name")
    s.add_argument("--time-limit", type=float,
                   help="seconds for whichever method runs (overrides solver.time_limit_s and the methods' limits)")
    s.add_argument("--seed", type=_seed, default=0, help="seed for aco and gd (a non-negative integer)")
    s.add_argument("--model", default="coverage", help="model for --method milp: a name in models/ or a .py file")
    s.add_argument("--json", action="store_true", help="one JSON object on stdout")
    s.add_argument("--out", help="folder for the plan JSON and the turning-point CSV")
    s.add_argument("--export", choices=("qgc", "wpl", "kml", "geojson"), help="also export the mission")
    s.add_argument("--origin", help="LON,LAT of a metric instance's (0, 0), for --export")
    s.set_defaults(func=cmd_solve)

    e = sub.add_parser("evaluate", help="time and check a given plan")
    e.add_argument("instance")
    e.add_argument("plan")
    e.add_argument("--operators", type=int)
    e.add_argument("--tolerance", type=float, default=5.0, help="metres for matching turning points to rows")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=cmd_evaluate)

    d = sub.add_parser("dat", help="write the Pyomo .dat file of an instance for a model in models/")
    d.add_argument("instance")
    d.add_argument("--model", default="coverage", choices=("coverage", "priority"))
    d.add_argument("--config", help="TOML config (target rule, targets per UAV) for --model priority")
    d.add_argument("--uavs", type=int)
    d.add_argument("--operators", type=int)
    d.add_argument("-o", "--output")
    d.set_defaults(func=cmd_dat)

    x = sub.add_parser("export", help="export a plan JSON to ground-station and map formats")
    x.add_argument("plan")
    x.add_argument("--format", required=True, choices=("qgc", "wpl", "kml", "geojson"))
    x.add_argument("--out", required=True)
    x.add_argument("--origin", help="LON,LAT of a metric plan's (0, 0)")
    x.add_argument("--altitude", type=float, help="flight altitude in metres (default: the plan's)")
    x.set_defaults(func=cmd_export)

    mt = sub.add_parser("methods", help="every method, its kind and its parameters")
    mt.add_argument("--json", action="store_true", help="one JSON array on stdout")
    mt.set_defaults(func=cmd_methods)

    q = sub.add_parser("reproduce", help="the paper's experiments: tables, CSV and figures")
    q.add_argument("--out", default="results")
    q.add_argument("--config", help="TOML config (solver and method parameters)")
    q.add_argument("--grid", help="TOML experiment grid (default: instances/reproduce.toml of the checkout)")
    q.add_argument("--seed", type=_seed, help="overrides the grid's seeds")
    q.add_argument("--quiet", action="store_true")
    q.set_defaults(func=cmd_reproduce)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"cppmodel: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except PlanError as exc:
        print(f"cppmodel: internal error, a plan failed the checker: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. piped into head
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
