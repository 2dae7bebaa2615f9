"""The plan as a map in one HTML file: area, rows, each UAV's route and times, targets, wind.

The page is self-contained -- inline SVG and CSS, no script and no tiles -- so it opens
offline, in any browser, and prints. (folium would link Leaflet from a CDN, and neither
folium nor branca ships Leaflet's JS and CSS to inline, so this draws its own SVG.) The
map is drawn in the planning frame (metres, north up; for lon/lat instances the local
azimuthal equidistant frame, so the shapes and the scale bar are true on the ground).
Hovering a turning point, target or the launch point shows its coordinates (lon/lat
where the instance has a CRS); the checkboxes above the map show or hide each UAV.

``map_html(run)`` is what ``solve --out`` writes, beside the PNG; ``write_map(run, path)`` writes it alone.
"""

from __future__ import annotations

import html
import math
import os
from pathlib import Path

from cppmodel.app.colours import uav_colour
from cppmodel.plans.checker import sorties_of
from cppmodel.pipeline import Run

WIDTH, HEIGHT = 960, 640  # the SVG's size on screen (px); it scales with the window
CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:16px;color:#222;background:#fff}
h1{font-size:18px;margin:0 0 4px} p.sub{margin:0 0 10px;color:#555}
.map{border:1px solid #ccc;max-width:100%;height:auto;background:#f4f8fb}
table{border-collapse:collapse;margin:10px 0} td,th{padding:2px 10px;border-bottom:1px solid #eee;text-align:right}
th{background:#fafafa} td.l,th.l{text-align:left} .sw{display:inline-block;width:14px;height:14px;vertical-align:middle}
label{margin-right:14px} .note{color:#666;font-size:12px}
"""


class _Frame:
    """Planning coordinates (x east, y north, metres) to SVG pixels, north up, one scale."""

    def __init__(self, points: list[tuple[float, float]]) -> None:
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        span = max(x1 - x0, y1 - y0, 1.0)
        pad = 0.06 * span
        self.x0, self.y1 = x0 - pad, y1 + pad
        self.k = min(WIDTH / (x1 - x0 + 2 * pad or 1.0), HEIGHT / (y1 - y0 + 2 * pad or 1.0))

    def xy(self, p) -> str:
        return f"{(p[0] - self.x0) * self.k:.2f},{(self.y1 - p[1]) * self.k:.2f}"

    def path(self, pts) -> str:
        return " ".join(self.xy(p) for p in pts)


def _where(inst, p) -> str:
    """A point's coordinates for a tooltip: lon/lat where the instance has a CRS, else metres."""
    if inst.projector is not None:
        lon, lat = inst.projector.to_lonlat([p])[0]
        return f"{lat:.6f}, {lon:.6f} (lat, lon)"
    return f"x {p[0]:.1f} m, y {p[1]:.1f} m"


def _area_svg(run: Run, f: _Frame) -> list[str]:
    inst, out = run.inst, []
    if inst.polygon is not None:
        d = "M" + f.path(inst.polygon) + "Z" + "".join("M" + f.path(h) + "Z" for h in inst.holes)
        out.append(f'<path d="{d}" fill="#dcebf5" fill-rule="evenodd" stroke="#4a6f8a" stroke-width="1.5">'
                   f"<title>{html.escape(inst.name)}: search area</title></path>")
    width = (run.sweep.footprint_m or 0.0) * f.k
    for i, r in enumerate(run.sweep.rows):
        if width > 0:
            out.append(f'<polyline points="{f.path([r.start, r.end])}" stroke="#9fb8c8" stroke-opacity="0.35" '
                       f'stroke-width="{width:.2f}" stroke-linecap="butt" fill="none"/>')
        out.append(f'<polyline points="{f.path([r.start, r.end])}" stroke="#888" stroke-width="1" fill="none">'
                   f"<title>row {i}: {r.length:.0f} m</title></polyline>")
    return out


def _route_svg(run: Run, f: _Frame) -> list[str]:
    out = []
    for u in run.plan.uavs:
        if not u.route:
            continue
        c = uav_colour(u.uav)
        pts = list(u.route)
        out.append(f'<g class="uav{u.uav}"><title>UAV {u.uav}: {u.time_min:.2f} min (delay '
                   f"{u.launch_delay_min:g}, flight {u.flight_min:.2f})</title>")
        for s in sorties_of(pts, run.inst.launch, 1e-6):  # each sortie: solid over the rows, dashed to and from
            out.append(f'<polyline points="{f.path(s[1:-1])}" stroke="{c}" stroke-width="2.2" fill="none"/>')
            for leg in ((s[0], s[1]), (s[-2], s[-1])):
                out.append(f'<polyline points="{f.path(leg)}" stroke="{c}" stroke-width="1.4" '
                           'stroke-dasharray="5 4" fill="none"/>')
        for k, p in enumerate((q for q in pts[1:-1] if q != run.inst.launch), start=1):
            x, y = f.xy(p).split(",")
            out.append(f'<circle cx="{x}" cy="{y}" r="3" fill="{c}"><title>UAV {u.uav}, turning point {k}: '
                       f"{_where(run.inst, p)}</title></circle>")
        out.append("</g>")
    return out


def _marks_svg(run: Run, f: _Frame) -> list[str]:
    inst, out = run.inst, []
    for t in inst.targets:
        x, y = (float(v) for v in f.xy(t.position).split(","))
        out.append(f'<rect x="{x - 6:.2f}" y="{y - 6:.2f}" width="12" height="12" fill="none" stroke="#c00" '
                   f'stroke-width="2"><title>target {t.priority} {html.escape(t.name)}: '
                   f"{_where(inst, t.position)}</title></rect>"
                   f'<text x="{x + 8:.2f}" y="{y - 8:.2f}" fill="#c00" font-size="13">{t.priority}</text>')
    x, y = (float(v) for v in f.xy(inst.launch).split(","))
    star = " ".join(f"{x + r * math.sin(a):.2f},{y - r * math.cos(a):.2f}" for a, r in
                    ((i * math.pi / 5, 11 if i % 2 == 0 else 4.5) for i in range(10)))
    out.append(f'<polygon points="{star}" fill="gold" stroke="#000" stroke-width="1">'
               f"<title>launch point: {_where(inst, inst.launch)}</title></polygon>")
    return out + _decor_svg(run, f)


def _decor_svg(run: Run, f: _Frame) -> list[str]:
    """Scale bar and north arrow (bottom left), the wind (top right) where the instance has one."""
    metres = 10 ** math.floor(math.log10(max(WIDTH / 5 / f.k, 1e-9)))
    metres *= 5 if metres * 5 * f.k < WIDTH / 4 else (2 if metres * 2 * f.k < WIDTH / 4 else 1)
    px, y = metres * f.k, HEIGHT - 18
    label = f"{metres / 1000:g} km" if metres >= 1000 else f"{metres:g} m"
    out = [f'<path d="M20,{y} h{px:.1f}" stroke="#000" stroke-width="3"/>',
           f'<text x="20" y="{y - 6}" font-size="12">{label}</text>',
           '<path d="M30,70 l-8,18 h16 z" fill="#000"/><text x="25" y="62" font-size="14">N</text>']
    wind = run.inst.wind
    if wind is not None and wind.speed_m_per_s > 0:
        ex, ny = wind.vector
        n = math.hypot(ex, ny)
        cx, cy, r = WIDTH - 80, 60, 30
        x1, y1 = cx + r * ex / n, cy - r * ny / n
        out.append(f'<g><title>wind {wind.speed_m_per_s:g} m/s from {wind.from_deg:g} deg</title>'
                   f'<circle cx="{cx}" cy="{cy}" r="{r + 8}" fill="#fff" fill-opacity="0.8" stroke="#999"/>'
                   f'<line x1="{2 * cx - x1:.1f}" y1="{2 * cy - y1:.1f}" x2="{x1:.1f}" y2="{y1:.1f}" '
                   'stroke="#0a5" stroke-width="3" marker-end="url(#head)"/>'
                   f'<text x="{WIDTH - 8}" y="{cy + r + 24}" font-size="12" text-anchor="end">wind '
                   f"{wind.speed_m_per_s:g} m/s from {wind.from_deg:g}&#176;</text></g>")
    return out


def _tables(run: Run) -> list[str]:
    p = run.plan
    many = any(len(u.sorties) > 1 for u in p.uavs)  # a column of sorties only where some UAV lands between rows
    out = ['<table><tr><th class="l">UAV</th><th>delay min</th><th>flight min</th><th>time min</th>'
           + ('<th class="l">sorties (flight min each)</th>' if many else "")
           + '<th class="l">rows (r: flown end to start)</th></tr>']
    for u in p.uavs:
        c = uav_colour(u.uav)
        rows = " ".join(f"{r}{'r' if v else ''}" for r, v in zip(u.rows, u.reversed)) or "(not used)"
        flights = ", ".join(f"{f:.2f}" for f in u.sorties) if len(u.sorties) > 1 else "1" if u.route else "-"
        out.append(f'<tr><td class="l"><span class="sw" style="background:{c}"></span> {u.uav}</td>'
                   f"<td>{u.launch_delay_min:.2f}</td><td>{u.flight_min:.2f}</td><td>{u.time_min:.2f}</td>"
                   + (f'<td class="l">{flights}</td>' if many else "") + f'<td class="l">{rows}</td></tr>')
    out.append("</table>")
    if p.targets:
        out.append('<table><tr><th class="l">target</th><th>priority</th><th>row</th><th>UAV</th>'
                   "<th>detected at min</th></tr>")
        for t in p.targets:
            when = "-" if t.detection_time_min is None else f"{t.detection_time_min:.2f}"
            out.append(f'<tr><td class="l">{html.escape(t.name)}</td><td>{t.priority}</td><td>{t.row}</td>'
                       f"<td>{t.uav if t.uav is not None else '-'}</td><td>{when}</td></tr>")
        out.append("</table>")
    return out


def map_html(run: Run) -> str:
    """The whole page as a string."""
    inst, plan = run.inst, run.plan
    pts = list(inst.polygon or ()) + [inst.launch] + [t.position for t in inst.targets]
    pts += [p for r in run.sweep.rows for p in (r.start, r.end)] + [p for u in plan.uavs for p in u.route]
    f = _Frame(pts)
    used = [u.uav for u in plan.uavs if u.route]
    toggles = "".join(f'<input type="checkbox" id="t{k}" checked><label for="t{k}">UAV {k}</label>' for k in used)
    hide = "".join(f"#t{k}:not(:checked)~svg .uav{k}{{display:none}}" for k in used)
    span = "-" if plan.makespan_min is None else f"{plan.makespan_min:.3f} min"
    frame = inst.projector.local_crs if inst.projector is not None else "plain metres, no CRS"
    svg = [f'<svg class="map" xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" '
           f'viewBox="0 0 {WIDTH} {HEIGHT}"><defs><marker id="head" markerWidth="8" markerHeight="8" refX="6" '
           'refY="4" orient="auto"><path d="M0,0 L8,4 L0,8 z" fill="#0a5"/></marker></defs>',
           *_area_svg(run, f), *_route_svg(run, f), *_marks_svg(run, f), "</svg>"]
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(inst.name)}: {html.escape(plan.method)}</title>",
        f"<style>{CSS}{hide}</style></head><body>",
        f"<h1>{html.escape(inst.name)}</h1>",
        f'<p class="sub">method {html.escape(plan.method)}, status {plan.status}, makespan {span}, '
        f"{len(run.sweep.rows)} rows, {inst.fleet.uavs} UAVs, {inst.fleet.operators} operator(s)</p>",
        f"<div>{toggles}", *svg, "</div>", *_tables(run),
        f'<p class="note">Drawn north up in the planning frame ({html.escape(frame)}); shaded bands are the '
        "rows' footprints; dashed legs are each sortie's flights out to its first row and back. Hover a point for its "
        "coordinates. No tiles or scripts: this page works offline.</p>",
        "</body></html>", ""])


def write_map(run: Run, path: str | os.PathLike) -> Path:
    """Write the plan's HTML map to ``path`` (whole or not at all) and return the path."""
    from cppmodel.app.io import write_text

    return write_text(path, map_html(run))
