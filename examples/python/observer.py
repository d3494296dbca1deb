#!/usr/bin/env python3
"""A lossless observer of a rotorsim SITL run, written from docs/messages.md alone (PyPI
`iceoryx2==0.10.0`): it records every tick's ground truth, estimate and motor command of one
vehicle to a CSV file and acknowledges each tick, so the world waits for it.

    rotorsim sitl worlds/hover.toml --instance demo --observers 1 --lossless &
    python3 examples/python/observer.py --instance demo --out observed.csv

It may start before or after `sitl` (the world holds tick 0 until it has joined) and exits
after the END tick, 0 if it saw every tick from 0 to END.
"""

import argparse
import csv
import os
import sys
import time

import rotorsim_peer as rp


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", required=True)
    ap.add_argument("--vehicle", default="quad")
    ap.add_argument("--out", required=True, help="CSV: tick,t,px,py,pz,est_pz,cmd0..cmd3,armed")
    ap.add_argument("--name", default="observer-0", help="this node's name")
    ap.add_argument("--timeout", type=float, default=60.0, help="s without a tick before giving up")
    args = ap.parse_args()

    bus = rp.Bus(args.instance, args.name)
    v = args.vehicle
    # Subscribers and the listener first; the clock subscriber (what the world counts) and the
    # ack publisher last, so that once counted, this observer is ready.
    odometry = bus.subscriber(v, "vehicle_odometry", rp.VehicleOdometry)
    estimate = bus.subscriber(v, "vehicle_state_estimate", rp.VehicleStateEstimate)
    motors = bus.subscriber(v, "actuator_motors", rp.ActuatorMotors)
    # Woken whenever a controller (or another observer) answers the world.
    woken = bus.listener(rp.WORLD_SCOPE, "wake_world")
    clock = bus.subscriber(v, "clock", rp.Clock)
    ack = bus.publisher(rp.WORLD_SCOPE, "observer_ack", rp.ObserverAck)
    wake_world = bus.notifier(rp.WORLD_SCOPE, "wake_world")

    pid = os.getpid()
    clocks, odos, ests, cmds = {}, {}, {}, {}
    next_tick = 0
    end = None
    last_progress = time.monotonic()
    with open(args.out, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["tick", "t", "px", "py", "pz", "est_pz", "cmd0", "cmd1", "cmd2", "cmd3", "armed"])
        while end is None or next_tick <= end:
            # Part of a tick already in: the rest is on its way (a publisher delivers to its
            # subscribers one after another), look again soon.
            pending = any(next_tick in d for d in (clocks, odos, ests, cmds))
            rp.wait(woken, 0.001 if pending else 0.05)
            for m in rp.receive_all(clock, rp.Clock):
                clocks[m.stamp.tick] = m
                if m.flags & rp.CLOCK_END:
                    end = m.stamp.tick
            for m in rp.receive_all(odometry, rp.VehicleOdometry):
                odos[m.stamp.tick] = m
            for m in rp.receive_all(estimate, rp.VehicleStateEstimate):
                ests[m.stamp.tick] = m
            for m in rp.receive_all(motors, rp.ActuatorMotors):
                cmds[m.stamp.tick] = m
            # A tick is complete once its clock, odometry, estimate and command are all in.
            while all(next_tick in d for d in (clocks, odos, ests, cmds)):
                k = next_tick
                o, e, c = odos.pop(k), ests.pop(k), cmds.pop(k)
                clocks.pop(k)
                out.writerow(
                    [k, repr(o.stamp.time_ns * 1e-9), repr(o.position_m[0]), repr(o.position_m[1]),
                     repr(o.position_m[2]), repr(e.position_m[2])]
                    + [repr(c.control_rad_s[i]) for i in range(4)]
                    + [c.flags & rp.MOTORS_ARMED]
                )
                a = rp.ObserverAck()
                a.stamp = o.stamp
                a.pid = pid
                rp.send(ack, a)
                wake_world.notify()
                next_tick += 1
                last_progress = time.monotonic()
            if time.monotonic() - last_progress > args.timeout:
                print("observer: no tick for %.0f s after tick %d" % (args.timeout, next_tick - 1), file=sys.stderr)
                return 1
    print("observer: %d ticks, 0..%d" % (next_tick, end))
    return 0


if __name__ == "__main__":
    sys.exit(main())
