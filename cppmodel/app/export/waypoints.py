"""Ground-station missions: QGroundControl ``.plan`` and ``QGC WPL 110`` waypoint lists."""

from __future__ import annotations

from cppmodel.app.export.mission import Mission, Point

FIRMWARE_TYPES = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT values QGroundControl stores
DECIMALS = 9  # degrees; 1e-9 degree is about 0.1 mm
CMD_WAYPOINT, CMD_RTL, CMD_TAKEOFF = 16, 20, 22  # MAV_CMD_NAV_*
FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE_ALT = 0, 2, 3  # MAV_FRAME_*


def missions(m: Mission) -> list[tuple[str, dict]]:
    """One ground-station mission per UAV and sortie: (file suffix, the UAV dict with that sortie's points).

    A UAV that lands for a battery swap flies several missions, each from take-off to
    return-to-launch; their files are ``..._uav2_sortie1``, ``..._uav2_sortie2``.
    """
    out = []
    for u in m.uavs:
        pts, parts, cur = u["lonlat"], [], [u["lonlat"][0]]
        for p in pts[1:]:
            cur.append(p)
            if max(abs(p[0] - m.launch[0]), abs(p[1] - m.launch[1])) < 1e-9 and len(cur) > 2:
                parts.append(cur)
                cur = [p]
        if len(cur) > 1:
            parts.append(cur)
        for j, part in enumerate(parts, start=1):
            suffix = f"uav{u['uav']}" + (f"_sortie{j}" if len(parts) > 1 else "")
            out.append((suffix, {**u, "lonlat": part}))
    return out


def _qgc_item(seq: int, command: int, lonlat: Point, alt: float) -> dict:
    """A QGroundControl SimpleItem at a position, altitude relative to home (yaw unchanged)."""
    return {"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": FRAME_RELATIVE_ALT,
            "params": [0, 0, 0, None, round(lonlat[1], DECIMALS), round(lonlat[0], DECIMALS), alt],
            "type": "SimpleItem"}


def qgc(m: Mission, uav: dict, firmware: str) -> dict:
    """One UAV's mission as a QGroundControl ``.plan`` document."""
    alt = m.altitude
    own = uav.get("speed_m_per_s")  # heterogeneous fleets: each UAV's own speed
    speed = own if isinstance(own, (int, float)) and not isinstance(own, bool) and own > 0 else m.speed()
    items = [_qgc_item(1, CMD_TAKEOFF, m.launch, alt)]
    items += [_qgc_item(i, CMD_WAYPOINT, p, alt) for i, p in enumerate(uav["lonlat"][1:-1], start=2)]
    items.append({"autoContinue": True, "command": CMD_RTL, "doJumpId": len(items) + 1,
                  "frame": FRAME_MISSION, "params": [0, 0, 0, 0, 0, 0, 0], "type": "SimpleItem"})
    home = [round(m.launch[1], DECIMALS), round(m.launch[0], DECIMALS), 0]  # ground height unknown
    mission = {"cruiseSpeed": speed, "firmwareType": FIRMWARE_TYPES[firmware], "globalPlanAltitudeMode": 1,
               "hoverSpeed": speed, "items": items, "plannedHomePosition": home, "vehicleType": 2, "version": 2}
    return {"fileType": "Plan", "geoFence": {"circles": [], "polygons": [], "version": 2},
            "groundStation": "cppmodel", "mission": mission,
            "rallyPoints": {"points": [], "version": 2}, "version": 1}


def wpl(m: Mission, uav: dict) -> str:
    """One UAV's mission as ``QGC WPL 110`` text: home, takeoff, waypoints, RTL."""
    (lon0, lat0), alt = m.launch, m.altitude
    rows = [(1, FRAME_GLOBAL, CMD_WAYPOINT, lat0, lon0, 0.0),  # home; ground height unknown
            (0, FRAME_RELATIVE_ALT, CMD_TAKEOFF, lat0, lon0, alt)]
    rows += [(0, FRAME_RELATIVE_ALT, CMD_WAYPOINT, lat, lon, alt) for lon, lat in uav["lonlat"][1:-1]]
    rows.append((0, FRAME_RELATIVE_ALT, CMD_RTL, 0.0, 0.0, 0.0))
    lines = ["QGC WPL 110"]
    for index, (current, frame, command, lat, lon, z) in enumerate(rows):
        lines.append("\t".join([str(index), str(current), str(frame), str(command), "0", "0", "0", "0",
                                f"{lat:.{DECIMALS}f}", f"{lon:.{DECIMALS}f}", f"{z:.3f}", "1"]))
    return "\n".join(lines) + "\n"
