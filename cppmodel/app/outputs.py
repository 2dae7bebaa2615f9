"""What ``cppmodel solve`` writes besides its summary: the plan JSON, turning points, map and
figure (``--out``) and the mission files (``--export``), as one set, whole or not at all, with
the checks that run before solving (names the file system takes, what ``--export`` will need).
"""

from __future__ import annotations

from pathlib import Path


def out_stem(args, inst) -> str:
    """The stem of solve's --out files: the instance file's and the method's names."""
    return f"{Path(inst.path).stem}_{args.method}"


def names_fit(args, inst) -> None:
    """Every file solve will write has a name the file system takes: checked before solving, so that
    no set of outputs is left half written."""
    from cppmodel.app.io import check_name

    names = []
    if args.out:
        names.append(f"{out_stem(args, inst)}_turning_points.csv")  # the longest of the --out files
    if args.export:
        from cppmodel.app.export.mission import file_stem

        plan = {"instance": inst.name, "instance_file": str(inst.path), "method": args.method}
        names.append(f"{file_stem(plan, None)}_uav{inst.fleet.uavs}"
                     "_sortie999.waypoints")  # the longest a mission file's name can be
    for name in names:
        check_name(Path(name))


def export_preflight(args, inst, origin) -> None:
    """What --export will need (a frame on the map, an altitude, a folder), before solving."""
    from cppmodel.app.export.mission import preflight
    from cppmodel.app.io import check_output_dir

    preflight(inst.name, inst.crs, origin, args.altitude, inst.sensor.altitude_m if inst.sensor else None,
              args.export)
    check_output_dir(args.out or ".", "--out" if args.out else "--export without --out writes into the current folder,")


def write_solve_outputs(args, inst, result, d: dict, origin, say) -> None:
    """The plan JSON, turning points and map (--out) and the mission files (--export): written as
    one set, whole or not at all."""
    from cppmodel.app.io import csv_bytes, json_bytes, write_files
    from cppmodel.app.report import turning_points

    files = []
    if args.out:
        stem = out_stem(args, inst)
        out = Path(args.out)
        files += [(out / f"{stem}.json", json_bytes(d)),
                  (out / f"{stem}_turning_points.csv", csv_bytes(turning_points(d)))]
        if result.plan.has_routes:
            from cppmodel.app.webmap import map_html

            files.append((out / f"{stem}.html", map_html(result).encode("utf-8")))  # offline: inline SVG, no tiles
        if args.figure and result.plan.has_routes:
            files.append((out / f"{stem}.png", _drawn(result)))
    if args.export and result.plan.has_routes:
        from cppmodel.app.export import export_plan
        from cppmodel.errors import PlanRejected

        try:
            written = export_plan(d, args.export, args.out or ".", origin=origin, altitude_m=args.altitude,
                                  say=say, along=files)
        except PlanRejected:  # refused before anything was written: the plan JSON, map and table still are
            write_files(files)
            raise
        say(f"wrote {len(written)} mission file{'s' * (len(written) > 1)} ({args.export}) in "
              f"{Path(args.out or '.').resolve()}: " + ", ".join(p.name for p in written))
    elif files:
        write_files(files)


def _drawn(result) -> bytes:
    """The plan on its area (:func:`cppmodel.app.plotting.plot_plan`) as PNG bytes."""
    from cppmodel.app.io import figure_bytes
    from cppmodel.app.plotting import plot_plan, plt  # plotting selects the Agg backend

    fig, ax = plt.subplots(figsize=(8, 6))
    plot_plan(result, ax)
    png = figure_bytes(fig)
    plt.close(fig)
    return png
