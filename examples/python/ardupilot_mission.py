#!/usr/bin/env python3
"""Fly ArduCopter SITL (running against `rotorsim ardupilot`) through a short mission over
MAVLink, with pymavlink only: wait until armable, GUIDED, arm, take off to 10 m, hold 10 s, fly
10 m north, land, wait for the auto-disarm, then record EKF3's altitude on the ground.

    pip install pymavlink
    python3 examples/python/ardupilot_mission.py [--url tcp:127.0.0.1:5760] [--alt 10] [--hold 10]

Times are ArduPilot's (`time_boot_ms`), which is rotorsim's world time under lockstep (ArduPilot
takes its clock from the bridge's reply timestamps), so the printed phase times index rotorsim's
log.csv directly (column `t`). ArduPilot runs as fast as the bridge feeds it and its `--speedup`
allows, so every wait here is on ArduPilot's clock, not the wall clock. After the disarm the
script samples EKF3's altitude for `--ground` seconds: LOCAL_POSITION_NED z (relative to the EKF
origin, set on the ground at boot) and GLOBAL_POSITION_INT relative_alt (relative to home, set
at arming), and prints their mean, min and max as `ekf-ground` lines, to compare with the true
height in log.csv over the printed window. The script exits 0 only when the vehicle landed and
disarmed; it prints one `phase` line per step and a last `mission: ok` line.
"""

import argparse
import math
import sys
import threading
import time

from pymavlink import mavutil

M = mavutil.mavlink

# ArduCopter's custom modes (ArduCopter/mode.h).
GUIDED = 4
LAND = 9
# SYS_STATUS bit ArduPilot sets in onboard_control_sensors_health once its pre-arm checks pass.
PREARM_OK = M.MAV_SYS_STATUS_PREARM_CHECK
# Position-only setpoint: ignore velocity, acceleration, yaw and yaw rate (POSITION_TARGET_TYPEMASK).
POSITION_ONLY = 0b0000_1101_1111_1000


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="tcp:127.0.0.1:5760", help="ArduPilot's MAVLink link (SERIAL0)")
    ap.add_argument("--alt", type=float, default=10.0, help="take-off altitude, m")
    ap.add_argument("--hold", type=float, default=10.0, help="hold time, s (ArduPilot time)")
    ap.add_argument("--north", type=float, default=10.0, help="distance flown north, m")
    ap.add_argument("--ground", type=float, default=20.0, help="EKF altitude sampled on the ground after the disarm, s")
    ap.add_argument("--wall-timeout", type=float, default=900.0, help="give up after this many wall seconds")
    a = ap.parse_args()

    deadline = time.monotonic() + a.wall_timeout
    mav = None
    while mav is None:  # ArduPilot opens its TCP port only once it has started
        try:
            mav = mavutil.mavlink_connection(a.url, source_system=255, source_component=190, autoreconnect=True)
        except OSError as e:
            if time.monotonic() > deadline:
                sys.exit(f"cannot connect to {a.url}: {e}")
            time.sleep(0.5)
    while True:
        hb = mav.recv_match(type="HEARTBEAT", blocking=True, timeout=a.wall_timeout)
        if hb is None:
            sys.exit("no heartbeat from ArduPilot")
        if hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA:
            break
    target = (hb.get_srcSystem(), hb.get_srcComponent())
    print(f"connected to system {target[0]} component {target[1]}", flush=True)

    # A ground station's heartbeat, on the wall clock (ArduPilot may run faster than real time).
    stop = threading.Event()
    lock = threading.Lock()

    def beat():
        while not stop.is_set():
            with lock:
                mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE)
            time.sleep(0.1)

    threading.Thread(target=beat, daemon=True).start()

    state = {"t_ms": 0, "armed": False, "mode": None, "x": None, "y": None, "z": None, "rel_alt": None,
             "landed": None, "prearm": False, "fix": 0, "acks": {}, "samples": None}

    def pump(timeout=0.05):
        m = mav.recv_match(blocking=True, timeout=timeout)
        while m is not None:
            t = m.get_type()
            if t == "HEARTBEAT" and m.get_srcSystem() == target[0] and m.get_srcComponent() == target[1]:
                state["armed"] = bool(m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
                state["mode"] = m.custom_mode
            elif t == "LOCAL_POSITION_NED":
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
                state["x"], state["y"], state["z"] = m.x, m.y, m.z
                if state["samples"] is not None:
                    state["samples"]["local_z"].append((m.time_boot_ms, m.z))
            elif t in ("ATTITUDE", "SYSTEM_TIME"):
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
            elif t == "GLOBAL_POSITION_INT":
                state["t_ms"] = max(state["t_ms"], m.time_boot_ms)
                state["gpos"] = (m.lat, m.lon, m.alt)
                state["rel_alt"] = m.relative_alt / 1000.0
                if state["samples"] is not None:
                    state["samples"]["rel_alt"].append((m.time_boot_ms, m.relative_alt / 1000.0))
            elif t == "SYS_STATUS":
                state["prearm"] = bool(m.onboard_control_sensors_health & PREARM_OK)
            elif t == "GPS_RAW_INT":
                state["fix"] = m.fix_type
            elif t == "EXTENDED_SYS_STATE":
                state["landed"] = m.landed_state
            elif t == "COMMAND_ACK":
                state["acks"][m.command] = m.result
            elif t == "STATUSTEXT":
                print(f"  ArduPilot: {m.text}", flush=True)
            m = mav.recv_match(blocking=False)

    def fail(why):
        stop.set()
        sys.exit(why)

    def wait(cond, what):
        while not cond():
            if time.monotonic() > deadline:
                fail(f"timed out waiting for {what} (ArduPilot time {t_s():.3f} s)")
            pump()

    def t_s():
        return state["t_ms"] / 1000.0

    def wait_sim(seconds, what):
        t_end = t_s() + seconds
        wait(lambda: t_s() >= t_end, what)

    def command(cmd, *params, retries=20):
        """COMMAND_LONG until ArduPilot acknowledges it; True when accepted."""
        p = list(params) + [0.0] * (7 - len(params))
        for _ in range(retries):
            state["acks"].pop(cmd, None)
            with lock:
                mav.mav.command_long_send(target[0], target[1], cmd, 0, *p)
            end = time.monotonic() + 1.0
            while time.monotonic() < end and cmd not in state["acks"]:
                pump()
            result = state["acks"].get(cmd)
            if result == M.MAV_RESULT_ACCEPTED:
                return True
            if result is not None and result != M.MAV_RESULT_TEMPORARILY_REJECTED:
                return False
            if time.monotonic() > deadline:
                break
        return False

    def set_mode(mode, name):
        if not command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode):
            fail(f"mode {name} refused")
        wait(lambda: state["mode"] == mode, f"mode {name}")

    def phase(name):
        print(f"phase {name} t={t_s():.3f} s  x={state['x']} y={state['y']} z={state['z']} "
              f"rel_alt={state['rel_alt']}", flush=True)

    for msg_id, hz in [(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50), (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 50),
                       (M.MAVLINK_MSG_ID_ATTITUDE, 20), (M.MAVLINK_MSG_ID_SYS_STATUS, 5),
                       (M.MAVLINK_MSG_ID_GPS_RAW_INT, 5), (M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 10)]:
        command(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, retries=5)

    # Armable: GPS 3-D fix, EKF3 on it (a local and a global position) and pre-arm checks passed.
    phase("waiting-for-ekf")
    wait(lambda: state["fix"] >= 3 and state["z"] is not None and state.get("gpos") is not None
         and state["prearm"], "pre-arm checks (GPS, EKF3)")
    phase("armable")
    set_mode(GUIDED, "GUIDED")
    phase("guided")
    # ArduPilot may still refuse for a moment (e.g. the EKF settling): retry on its clock.
    t_give_up = t_s() + 60.0
    while not command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, retries=1):
        if t_s() > t_give_up or time.monotonic() > deadline:
            fail("ArduPilot never accepted the arm command")
        wait_sim(1.0, "the next arming attempt")
    wait(lambda: state["armed"], "armed")
    phase("armed")
    z0 = state["z"]
    if not command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, a.alt):
        fail("take-off refused")
    phase("takeoff")
    wait(lambda: state["z"] <= z0 - (a.alt - 0.1), "the take-off altitude")
    phase("at-altitude")
    # Let the take-off transient settle into GUIDED's position hold before the measured hold.
    wait_sim(5.0, "settling")
    x_hold, y_hold, z_hold = state["x"], state["y"], state["z"]
    phase("hold-start")
    wait_sim(a.hold, "the end of the hold")
    phase("hold-end")

    # 10 m north of the hold point, same east and height (LOCAL_NED: relative to the EKF origin).
    with lock:
        mav.mav.set_position_target_local_ned_send(
            0, target[0], target[1], M.MAV_FRAME_LOCAL_NED, POSITION_ONLY,
            x_hold + a.north, y_hold, z_hold, 0, 0, 0, 0, 0, 0, 0, 0)
    phase("north")
    wait(lambda: state["x"] >= x_hold + a.north - 0.2, f"{a.north:g} m north")
    phase("at-north")
    wait_sim(5.0, "settling at the north point")
    phase("north-hold-end")
    set_mode(LAND, "LAND")
    phase("land")
    wait(lambda: state["landed"] == M.MAV_LANDED_STATE_ON_GROUND or not state["armed"], "touch-down")
    phase("landed")
    wait(lambda: not state["armed"], "the auto-disarm")
    phase("disarmed")

    # EKF3's altitude on the ground, after the landing.
    state["samples"] = {"local_z": [], "rel_alt": []}
    t0 = t_s()
    wait_sim(a.ground, "the ground samples")
    t1 = t_s()
    print(f"ekf-ground window t={t0:.3f}..{t1:.3f} s", flush=True)
    for key, label in [("local_z", "LOCAL_POSITION_NED.z (down, from the EKF origin)"),
                       ("rel_alt", "GLOBAL_POSITION_INT.relative_alt (up, from home)")]:
        v = [s for _, s in state["samples"][key]]
        if not v:
            fail(f"no {key} samples on the ground")
        print(f"ekf-ground {key} mean={sum(v) / len(v):+.4f} min={min(v):+.4f} max={max(v):+.4f} m "
              f"n={len(v)}  {label}", flush=True)
    stop.set()
    print("mission: ok", flush=True)


if __name__ == "__main__":
    main()
