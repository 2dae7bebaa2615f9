"""What each ``cppmodel`` subcommand does: parse nothing, call the library, print, write whole files.

:mod:`cppmodel.app.cli` builds the parser and maps each subcommand to one ``cmd_*``
function here; each returns the exit status (0 a plan or a file, 1 no plan, 2 bad input).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys

from cppmodel.app import outputs
from cppmodel.errors import InputError


def _positive_flags(args, *names: str) -> None:
    """Flags that must be positive numbers, checked before any work."""
    for name in names:
        v = getattr(args, name, None)
        if v is not None and not (v > 0 and v != float("inf")):
            raise InputError(f"--{name.replace('_', '-')} must be a positive "
                             f"{'integer' if isinstance(v, int) else 'number'}, got {v}.")


def _load(args):
    from cppmodel.area.reader import load_instance

    _positive_flags(args, "uavs", "operators")
    inst = load_instance(args.instance)
    if getattr(args, "uavs", None) is not None or getattr(args, "operators", None) is not None:
        inst = inst.with_fleet(getattr(args, "uavs", None), getattr(args, "operators", None))
    return inst


def _print_json(obj) -> None:
    sys.stdout.write(json.dumps(obj, indent=2) + "\n")


def _progress(line: str) -> None:
    """A progress line on stderr (stdout stays the command's output)."""
    print(f"cppmodel: {line}", file=sys.stderr, flush=True)


def cmd_rows(args) -> int:
    from cppmodel.area.geometry import area_polygon, covered_fraction
    from cppmodel.area.limits import check_size
    from cppmodel.config import Limits
    from cppmodel.pipeline import choose_rows

    inst = _load(args)
    check_size(inst, Limits().max_rows)
    s, _ = choose_rows(inst, None if args.quiet else _progress)
    rows = [{"start": a, "end": b, **({"label": r.label} if r.label else {})}
            for r, (a, b) in ((r, inst.to_output([r.start, r.end])) for r in s.rows)]
    covered = (covered_fraction(area_polygon(inst), s.rows, s.footprint_m)
               if inst.polygon is not None and s.footprint_m else None)
    if args.json:
        _print_json({**s.to_dict(), **s.choice(), "covered_fraction": covered, "rows": rows})
        return 0
    print(f"{inst.name}  ({inst.path})")
    print(f"sweep angle {s.sweep_angle_deg:.4f} deg   h_min {s.h_min_m:.3f} m   N_l {s.n_rows}   "
          f"d_l {s.spacing_m:.3f} m   footprint {'-' if s.footprint_m is None else f'{s.footprint_m:.3f}'} m"
          + (f"   {len(s.rows)} segments" if len(s.rows) != s.n_rows else ""))
    if covered is not None:
        print(f"covered fraction of the area: {covered:.4f}")
    nd = 7 if inst.crs is not None else 2  # lon/lat needs decimals
    w = nd + 6
    print(f"{'row':>4} {'start x':>{w}} {'start y':>{w}} {'end x':>{w}} {'end y':>{w}} {'length m':>9}  label")
    for i, (r, row) in enumerate(zip(rows, s.rows)):
        print(f"{i:>4} {r['start'][0]:>{w}.{nd}f} {r['start'][1]:>{w}.{nd}f} {r['end'][0]:>{w}.{nd}f} "
              f"{r['end'][1]:>{w}.{nd}f} {row.length:>9.2f}  {row.label or ''}")
    return 0


def cmd_solve(args) -> int:
    from cppmodel.app.report import plan_dict, summary
    from cppmodel.methods import registry
    from cppmodel.pipeline import load_config, run

    cfg = load_config(args.config).with_solver_name(args.solver)
    origin = _origin(args.origin)  # flags first: fail before solving
    if args.model is not None:
        from dataclasses import fields

        if "model" not in {f.name for f in fields(registry.get(args.method).params)}:
            raise InputError(f"--model is a Pyomo model file for the MILP methods (milp, milp-priority); "
                             f"method {args.method} takes none.")
    if args.out is not None and not str(args.out).strip():
        raise InputError("--out needs a folder name, got an empty one.")
    if args.figure and not args.out:
        raise InputError("--figure draws the plan into the --out folder; give --out DIR as well.")
    for flag in ("origin", "altitude"):
        if getattr(args, flag) is not None and not args.export:
            raise InputError(f"--{flag} is for the mission files of --export; give --export FORMAT as well.")
    _positive_flags(args, "time_limit", "iterations", "altitude")
    if args.out:
        from cppmodel.app.io import check_output_dir

        check_output_dir(args.out, "--out")
    if registry.get(args.method).uses_solver or args.solver or args.config:
        from cppmodel.modeling.solvers import check_solver

        where = "--solver" if args.solver else ("solver.name" + (f" in {args.config}" if args.config else ""))
        check_solver(cfg.solver, flag=where)  # before any model
    inst = _load(args)
    if args.export:
        outputs.export_preflight(args, inst, origin)
    outputs.names_fit(args, inst)
    progress = None if args.quiet else _progress
    _unseeded(args, registry.get(args.method), progress)
    with _stdout_on_stderr(args.json):  # stdout is the JSON's alone: a solver's log or Pyomo's warnings go aside
        result = run(inst, args.method, cfg, seed=args.seed or 0, model=args.model, time_limit_s=args.time_limit,
                     iterations=args.iterations, progress=progress)
    _unseeded(args, registry.get(args.method), progress, result.plan)
    d = plan_dict(result)
    if origin is not None and args.export:  # where the missions put the metric frame's (0, 0): export finds it
        from cppmodel.plans.planfile import with_checksum

        d = with_checksum({**d, "origin_lonlat": list(origin)})
    outputs.write_solve_outputs(args, inst, result, d, origin, _note)
    if args.json:
        _print_json(d)
    else:
        print(summary(result))
    return 0 if result.plan.has_routes else 1


@contextlib.contextmanager
def _stdout_on_stderr(on: bool):
    """While on, what is written to the process's stdout (file descriptor 1: a solver's log with
    ``[solver] tee``, Pyomo's warnings as it loads or builds a model file) goes to stderr instead. The
    descriptor is moved, not ``sys.stdout``, which Pyomo's TeeStream holds (it deadlocks if replaced)."""
    try:
        fd = sys.stdout.fileno() if on else None
    except (AttributeError, OSError, io.UnsupportedOperation):
        fd = None  # stdout is no file (captured in-process): nothing else writes to it
    if fd is None:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        os.dup2(sys.stderr.fileno(), fd)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


def _unseeded(args, method, progress, plan=None) -> None:
    """Say on stderr that ``--seed``/``--iterations`` changed nothing, where the method takes no seed.

    Before the run (``plan`` None): the methods that are not seeded, and ``--iterations`` for a
    MILP, which takes none. After it: ``--seed`` for a MILP whose warm start was not ``fast``'s,
    the one seeded part of a MILP run.
    """
    if progress is None or method.stochastic or method.name == "auto":
        return
    if plan is None:
        given = [f"--{f}" for f in ("seed", "iterations") if getattr(args, f) is not None
                 and (method.kind != "milp" or f == "iterations")]
        if given:
            progress(f"{' and '.join(given)}: method {method.name} is not seeded, so "
                     f"{'they change' if len(given) > 1 else 'it changes'} nothing (the seeded methods: fast, aco, "
                     "gd, aco-priority, gd-priority; auto and milp's warm start through fast)")
    elif method.kind == "milp" and args.seed is not None and plan.stats.get("warm_start") != "fast":
        progress(f"--seed: method {method.name} used it for nothing (its warm start: "
                 f"{plan.stats.get('warm_start') or 'none'}; only a warm start from fast is seeded)")


def cmd_evaluate(args) -> int:
    from cppmodel.plans.evaluate import evaluate
    from cppmodel.plans.planfile import read_plan

    inst = _load(args)
    _positive_flags(args, "tolerance")
    rep = evaluate(inst, read_plan(args.plan), operators=args.operators, tolerance_m=args.tolerance)
    if args.json:
        _print_json(rep)
    else:
        span = "no routes" if rep["makespan_min"] is None else f"makespan {rep['makespan_min']:.4f} min"
        print(f"{rep['instance']}: {len(rep['uavs'])} UAVs, {rep['operators']} operator(s)   "
              f"{span}   {'valid' if rep['valid'] else 'NOT VALID'}")
        for u in rep["uavs"]:
            print(f"  UAV {u['uav']}: delay {u['launch_delay_min']:.3f}  flight {u['flight_min']:.4f}  "
                  f"time {u['time_min']:.4f}  rows {u['rows']}")
        for t in rep["targets"]:
            when = "not searched" if t["uav"] is None else f"UAV {t['uav']} at {t['detection_time_min']:.4f} min"
            print(f"  target {t['name']} (priority {t['priority']}): row {t['row']}, {when}")
        for n in rep["notes"]:
            print(f"  note: {n}")
        for p in rep["problems"]:
            print(f"  problem: {p}")
    return 0 if rep["valid"] else 1


def cmd_dat(args) -> int:
    from cppmodel.app.io import write_text
    from cppmodel.area.geometry import generate_rows
    from cppmodel.pipeline import graph_of, load_config

    if args.output:
        from cppmodel.app.io import check_output_file

        check_output_file(args.output, "-o")
    from cppmodel.area.limits import check_dense, check_size

    cfg = load_config(args.config)
    inst = _load(args)
    check_size(inst, cfg.limits.max_rows)
    rows = generate_rows(inst).rows
    check_dense(len(rows), inst.fleet.uavs, f"dat --model {args.model}", cfg.limits.max_dense_mb)
    graph = graph_of(inst, rows)
    text = _dat_text(args.model, inst, rows, graph, cfg)
    if args.output:
        write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def _dat_text(model: str, inst, rows, graph, cfg) -> str:
    """The .dat of one model file for this instance: the printed model, the row models, the decomposition."""
    from cppmodel.datfile import dat_text
    from cppmodel.pipeline import target_rule
    from cppmodel.plans.targets import priority_rows

    if model == "coverage":
        return graph.to_dat()
    from cppmodel.methods.milp import load_model, model_data

    prio = priority_rows(inst, rows, target_rule(inst, cfg), cfg.max_targets_per_uav)
    if model == "priority":
        from cppmodel.methods.priority import decomposition_data
        from cppmodel.methods.registry import get, params_for

        data, _ = decomposition_data(graph, prio, params_for(get("priority"), cfg).max_rows)
        return dat_text(data, f"cppmodel decomposition data for models/priority.py: {inst.name}")
    name = "coverage_rows" if model == "rows" else model
    return dat_text(model_data(load_model(name), graph, prio, instance=inst.name, model=name, path=inst.path),
                    f"cppmodel data for models/{name}.py: {inst.name} (node 0 = launch, 2r+1/2r+2 = row r's ends)")


def _origin(text: str | None):
    if text is None:
        return None
    try:
        lon, lat = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--origin must be LON,LAT (two numbers), got {text!r}.") from None
    return lon, lat


def _note(line: str) -> None:
    print(f"cppmodel: {line}", file=sys.stderr)


def cmd_export(args) -> int:
    from cppmodel.app.export import export_plan
    from cppmodel.app.io import check_output_dir
    from cppmodel.plans.planfile import read_plan

    if not str(args.out).strip():
        raise InputError("--out needs a folder name, got an empty one.")
    check_output_dir(args.out, "--out")
    paths = export_plan(read_plan(args.plan), args.format, args.out, origin=_origin(args.origin),
                        altitude_m=args.altitude, say=_note)
    for p in paths:
        print(p)
    return 0


def cmd_reproduce(args) -> int:
    from cppmodel.app.io import check_output_dir
    from cppmodel.app.reproduce import reproduce

    check_output_dir(args.out, "--out")
    return reproduce(out=args.out, config=args.config, seed=args.seed, grid=args.grid, quiet=args.quiet,
                     workers=args.workers, scheduler=args.scheduler, timeout_s=args.timeout)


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
