"""Ground-station missions: QGroundControl ``.plan`` and ``QGC WPL 110`` waypoint lists."""

from __future__ import annotations

from cppmodel.app.export.mission import Mission, Point

FIRMWARE_TYPES = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT values QGroundControl stores
DECIMALS = 9  # degrees; 1e-9 degree is about 0.1 mm
CMD_WAYPOINT, CMD_RTL, CMD_TAKEOFF = 16, 20, 22  # MAV_CMD_NAV_*
CMD_CHANGE_SPEED, GROUND_SPEED = 178, 1  # MAV_CMD_DO_CHANGE_SPEED and its speed type (param 1)
FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE_ALT = 0, 2, 3  # MAV_FRAME_*


def missions(m: Mission) -> list[tuple[str, dict]]:
    """One ground-station mission per UAV and sortie: (file suffix, the UAV dict with that sortie's points).

    A UAV that lands for a battery swap flies several missions, each from take-off to
    return-to-launch; their files are ``..._uav2_sortie1``, ``..._uav2_sortie2``.
    """
    out = []
    for u in m.uavs:
        pts, parts, cur, first = u["lonlat"], [], [u["lonlat"][0]], 0
        for i, p in enumerate(pts[1:], start=1):
            cur.append(p)
            if max(abs(p[0] - m.launch[0]), abs(p[1] - m.launch[1])) < 1e-9 and len(cur) > 2:
                parts.append((first, cur))
                cur, first = [p], i
        if len(cur) > 1:
            parts.append((first, cur))
        ground = u.get("ground")
        for j, (first, part) in enumerate(parts, start=1):
            suffix = f"uav{u['uav']}" + (f"_sortie{j}" if len(parts) > 1 else "")
            legs = None if ground is None else ground[first:first + len(part) - 1]
            out.append((suffix, {**u, "lonlat": part, "ground": legs}))
    return out


def _speed(m: Mission, uav: dict) -> float:
    """The UAV's planned airspeed in m/s: its own (mixed fleets), else the plan's."""
    own = uav.get("speed_m_per_s")
    return own if isinstance(own, (int, float)) and not isinstance(own, bool) and own > 0 else m.speed()


def _legs(m: Mission, uav: dict) -> list[tuple[float | None, Point | None]]:
    """The mission's legs after the takeoff, in order: (ground speed to set or None, the waypoint it
    flies to, None for the return to launch). Each speed is a MAV_CMD_DO_CHANGE_SPEED (ground
    speed): with a wind, before every leg, the ground speed at which the plan's airspeed flies
    it, so that an autopilot that holds a ground speed flies the planned times; without one,
    before the first leg, the planned speed itself. The sorties' battery times hold at that
    speed only: at a vehicle's own default (PX4's 5 m/s cruise) a sortie planned for 17.8 min
    at 12 m/s would take 43."""
    pts, ground = uav["lonlat"], uav.get("ground")
    targets = [*pts[1:-1], None]
    if ground is None:
        return [(_speed(m, uav) if i == 0 else None, p) for i, p in enumerate(targets)]
    return [(ground[i], p) for i, p in enumerate(targets)]


def _qgc_item(seq: int, command: int, lonlat: Point, alt: float) -> dict:
    """A QGroundControl SimpleItem at a position, altitude relative to home (yaw unchanged)."""
    return {"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": FRAME_RELATIVE_ALT,
            "params": [0, 0, 0, None, round(lonlat[1], DECIMALS), round(lonlat[0], DECIMALS), alt],
            "type": "SimpleItem"}


def qgc(m: Mission, uav: dict, firmware: str) -> dict:
    """One UAV's mission as a QGroundControl ``.plan`` document."""
    alt = m.altitude
    speed = _speed(m, uav)  # heterogeneous fleets: each UAV's own speed
    items = [_qgc_item(1, CMD_TAKEOFF, m.launch, alt)]
    for g, p in _legs(m, uav):
        if g is not None:
            items.append({"autoContinue": True, "command": CMD_CHANGE_SPEED, "doJumpId": len(items) + 1,
                          "frame": FRAME_MISSION, "params": [GROUND_SPEED, round(g, 3), -1, 0, 0, 0, 0],
                          "type": "SimpleItem"})
        if p is not None:
            items.append(_qgc_item(len(items) + 1, CMD_WAYPOINT, p, alt))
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
    none = ("0", "0", "0", "0")
    rows = [(1, FRAME_GLOBAL, CMD_WAYPOINT, none, lat0, lon0, 0.0),  # home; ground height unknown
            (0, FRAME_RELATIVE_ALT, CMD_TAKEOFF, none, lat0, lon0, alt)]
    for g, p in _legs(m, uav):
        if g is not None:
            rows.append((0, FRAME_MISSION, CMD_CHANGE_SPEED, (str(GROUND_SPEED), f"{g:.3f}", "-1", "0"), 0.0, 0.0, 0.0))
        if p is not None:
            rows.append((0, FRAME_RELATIVE_ALT, CMD_WAYPOINT, none, p[1], p[0], alt))
    rows.append((0, FRAME_RELATIVE_ALT, CMD_RTL, none, 0.0, 0.0, 0.0))
    lines = ["QGC WPL 110"]
    for index, (current, frame, command, params, lat, lon, z) in enumerate(rows):
        lines.append("\t".join([str(index), str(current), str(frame), str(command), *params,
                                f"{lat:.{DECIMALS}f}", f"{lon:.{DECIMALS}f}", f"{z:.3f}", "1"]))
    return "\n".join(lines) + "\n"
