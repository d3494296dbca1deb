#!/usr/bin/env python3
"""Fly PX4 SITL (running against `rotorsim px4`) through a short mission over MAVLink, with
pymavlink only: arm, take off to 10 m, hold 10 s, fly 10 m north, land, wait for the disarm.

    pip install pymavlink
    python3 examples/python/px4_mission.py [--url udpin:127.0.0.1:14540] [--alt 10] [--hold 10]

Times are PX4's (`time_boot_ms`), which is rotorsim's world time under lockstep, so the printed
phase times index rotorsim's log.csv directly (column `t`). PX4 runs as fast as the bridge
feeds it, so every wait here is on PX4's clock, not the wall clock. The script exits 0 only
when the vehicle landed and disarmed; it prints one `phase` line per step and a last
`mission: ok` line.
"""

import argparse
import math
import sys
import threading
import time

from pymavlink import mavutil

M = mavutil.mavlink


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="udpin:127.0.0.1:14540", help="PX4's onboard MAVLink link")
    ap.add_argument("--alt", type=float, default=10.0, help="take-off altitude, m")
    ap.add_argument("--hold", type=float, default=10.0, help="hold time, s (PX4 time)")
    ap.add_argument("--north", type=float, default=10.0, help="distance flown north, m")
    ap.add_argument("--wall-timeout", type=float, default=600.0, help="give up after this many wall seconds")
    a = ap.parse_args()

    mav = mavutil.mavlink_connection(a.url, source_system=255, source_component=190)
    deadline = time.monotonic() + a.wall_timeout
    # PX4's autopilot component (other components, e.g. a camera, send heartbeats too).
    while True:
        hb = mav.recv_match(type="HEARTBEAT", blocking=True, timeout=a.wall_timeout)
        if hb is None:
            sys.exit("no heartbeat from PX4")
        if hb.autopilot == M.MAV_AUTOPILOT_PX4:
            break
    target = (hb.get_srcSystem(), hb.get_srcComponent())
    print(f"connected to system {target[0]} component {target[1]}", flush=True)

    # A ground station's heartbeat, fast enough on the wall clock that PX4 (faster than real
    # time) never sees the data link as lost.
    stop = threading.Event()

    def beat():
        while not stop.is_set():
            mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE)
            time.sleep(0.02)

    threading.Thread(target=beat, daemon=True).start()

    state = {"t_ms": 0, "armed": False, "z": None, "x": None, "y": None, "landed": None, "home": None}

    def pump(timeout=0.05):
        m = mav.recv_match(blocking=True, timeout=timeout)
        while m is not None:
            t = m.get_type()
            if t == "HEARTBEAT" and m.get_srcSystem() == target[0] and m.get_srcComponent() == target[1]:
                state["armed"] = bool(m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
            elif t == "LOCAL_POSITION_NED":
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
                state["x"], state["y"], state["z"] = m.x, m.y, m.z
            elif t == "ATTITUDE":
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
            elif t == "GLOBAL_POSITION_INT":
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
                state["gpos"] = (m.lat, m.lon, m.alt)
            elif t == "HOME_POSITION":
                state["home"] = (m.latitude, m.longitude, m.altitude)
            elif t == "EXTENDED_SYS_STATE":
                state["landed"] = m.landed_state
            elif t == "STATUSTEXT":
                print(f"  PX4: {m.text}", flush=True)
            m = mav.recv_match(blocking=False)

    def wait(cond, what):
        while not cond():
            if time.monotonic() > deadline:
                stop.set()
                sys.exit(f"timed out waiting for {what}")
            pump()

    def t_s():
        return state["t_ms"] / 1000.0

    def command(cmd, *params, retries=50):
        p = list(params) + [0.0] * (7 - len(params))
        for _ in range(retries):
            mav.mav.command_long_send(target[0], target[1], cmd, 0, *p)
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                m = mav.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.05)
                pump(0.0)
                if m is not None and m.command == cmd:
                    if m.result == M.MAV_RESULT_ACCEPTED:
                        return True
                    break
            if time.monotonic() > deadline:
                break
        return False

    def phase(name):
        print(f"phase {name} t={t_s():.3f} s  x={state['x']} y={state['y']} z={state['z']}", flush=True)

    for msg_id, hz in [(M.MAVLINK_MSG_ID_HOME_POSITION, 2), (M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 10)]:
        command(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, retries=5)

    wait(lambda: state["z"] is not None and state.get("gpos") is not None, "a local and global position")
    mav.mav.param_set_send(target[0], target[1], b"MIS_TAKEOFF_ALT", a.alt, M.MAV_PARAM_TYPE_REAL32)

    # Arm as soon as PX4's pre-arm checks pass (EKF aligned, GPS good).
    phase("waiting-for-arming")
    while not command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, retries=1):
        if time.monotonic() > deadline:
            sys.exit("PX4 never accepted the arm command")
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:
            pump()
    wait(lambda: state["armed"], "armed")
    phase("armed")
    z0 = state["z"]
    if not command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan):
        sys.exit("take-off refused")
    phase("takeoff")
    wait(lambda: state["z"] <= z0 - (a.alt - 0.1), "the take-off altitude")
    phase("at-altitude")
    # Let the take-off transient settle into PX4's hold (loiter) before the measured hold.
    t_settle = t_s() + 5.0
    wait(lambda: t_s() >= t_settle, "settling")
    phase("hold-start")
    t_end = t_s() + a.hold
    wait(lambda: t_s() >= t_end, "the end of the hold")
    phase("hold-end")

    lat, lon, alt_mm = state["gpos"]
    dlat = a.north / 111_132.954 * 1e7  # metres north to degE7 (WGS84, mid latitudes: < 0.5 % off)
    mav.mav.command_int_send(
        target[0], target[1], M.MAV_FRAME_GLOBAL, M.MAV_CMD_DO_REPOSITION, 0, 0,
        -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
        int(lat + dlat), int(lon), alt_mm / 1000.0)
    phase("north")
    x0 = 0.0
    wait(lambda: state["x"] >= x0 + a.north - 0.2, "10 m north")
    phase("at-north")
    t_settle = t_s() + 5.0
    wait(lambda: t_s() >= t_settle, "settling at the north point")
    phase("north-hold-end")
    if not command(M.MAV_CMD_NAV_LAND):
        sys.exit("land refused")
    phase("land")
    wait(lambda: state["landed"] == M.MAV_LANDED_STATE_ON_GROUND or not state["armed"], "touch-down")
    phase("landed")
    wait(lambda: not state["armed"], "the disarm")
    phase("disarmed")
    stop.set()
    print("mission: ok", flush=True)


if __name__ == "__main__":
    main()
