"""Tests for the HTML map of a plan (cppmodel.app.webmap), in a real browser where there is one.

Headless Chromium (Debian package ``chromium``) renders the page to a PNG with the
network off; the picture must not be blank: many non-white pixels, the UAVs' colours,
the area's fill. Skipped where Chromium is not installed.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from conftest import INSTANCES
from cppmodel.app.colours import PALETTE
from cppmodel.app.webmap import map_html, write_map
from cppmodel.area.reader import parse_instance
from cppmodel.pipeline import run
from cppmodel.tables import read_toml

CAY = INSTANCES / "geo" / "sand_cay_lonlat.toml"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


@pytest.fixture(scope="module")
def windy_run():
    """The lon/lat cay with a wind, solved by the paper's method (targets first)."""
    data = read_toml(CAY)
    data["wind"] = {"speed_m_per_s": 4.0, "from_deg": 250.0}
    return run(parse_instance(data, str(CAY)), "priority")


def test_page_holds_the_plan(windy_run):
    """Area, every row, every used UAV's route and time, the target, the launch point and the wind are on the page."""
    page = map_html(windy_run)
    plan = windy_run.plan
    assert page.startswith("<!DOCTYPE html>") and "<svg" in page
    assert page.count("<title>row ") == len(windy_run.sweep.rows)
    for u in plan.uavs:
        if u.route:
            assert f'class="uav{u.uav}"' in page and f"{u.time_min:.2f}" in page
    assert "target 1 Beacon" in page and "launch point: 10.368000, 114.475500 (lat, lon)" in page
    assert "wind 4 m/s from 250 deg" in page and "+proj=aeqd" in page


def test_page_needs_no_network(windy_run):
    """No scripts, stylesheets, images or fonts from elsewhere: the page works offline."""
    page = map_html(windy_run)
    assert "<script" not in page
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "@import" not in page and "url(http" not in page


def test_metric_instance_gets_a_map_in_metres(tmp_path):
    """An instance in plain metres is drawn too, its coordinates in metres."""
    from cppmodel.area.reader import load_instance

    r = run(load_instance(INSTANCES / "hongxiu.toml"), "exact")
    path = write_map(r, tmp_path / "m.html")
    page = path.read_text()
    assert "launch point: x " in page and "plain metres, no CRS" in page


def screenshot(html: Path, png: Path) -> None:
    """Render ``html`` with headless Chromium (no network, a throw-away profile) to ``png``."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", "--no-first-run",
                        f"--user-data-dir={profile}", f"--screenshot={png}", "--window-size=1000,800",
                        html.resolve().as_uri()], capture_output=True, timeout=120, check=False)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install -y chromium)")
def test_chromium_renders_a_map_not_a_blank_page(windy_run, tmp_path):
    """Chromium's picture of the page: over 15 % non-white pixels, the area's fill and the UAVs' colours."""
    import numpy as np
    from PIL import Image

    html = write_map(windy_run, tmp_path / "cay.html")
    png = tmp_path / "cay.png"
    screenshot(html, png)
    assert png.is_file() and png.stat().st_size > 10_000
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert img.shape[:2] == (800, 1000)
    non_white = (img.sum(axis=2) < 3 * 245).mean()
    assert non_white > 0.15
    colours = {tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for c in PALETTE[:2]} | {(0xdc, 0xeb, 0xf5)}
    for rgb in colours:  # each UAV's route and the area's fill appear in the picture
        near = (np.abs(img - np.asarray(rgb)).sum(axis=2) < 40).sum()
        assert near > 100, rgb


def test_each_sortie_is_drawn_with_its_own_legs_to_and_from_the_launch():
    """With battery swaps the legs home and out again between sorties are drawn dashed like the first and
    last legs (they were solid, as if searched), in the HTML map and the figure alike."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cppmodel.app.plotting import plot_plan

    data = read_toml(CAY)
    data["fleet"] |= {"max_flight_time_min": 4.5, "battery_swap_min": 2.0}
    r = run(parse_instance(data, str(CAY)), "fast")
    sorties = {u.uav: max(1, len(u.sorties)) for u in r.plan.uavs if u.route}
    assert max(sorties.values()) >= 2  # the battery makes some UAV land between sorties
    page = map_html(r)
    for k, n in sorties.items():
        group = page.split(f'<g class="uav{k}">')[1].split("</g>")[0]
        assert group.count('stroke-dasharray="5 4"') == 2 * n and group.count("<polyline") == 3 * n
    fig, ax = plt.subplots()
    plot_plan(r, ax)
    dotted = [ln for ln in ax.lines if ln.get_linestyle() == ":"]
    assert len(dotted) == 2 * sum(sorties.values())
    launch = tuple(r.inst.launch)
    for ln in ax.lines:
        if ln.get_linestyle() == "-" and ln.get_color() != "#bbbbbb":
            assert launch not in list(zip(ln.get_xdata(), ln.get_ydata()))  # no search line through the launch
    plt.close(fig)
