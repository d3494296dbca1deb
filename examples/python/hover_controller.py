#!/usr/bin/env python3
"""A hover controller for rotorsim in Python, written from docs/messages.md alone (PyPI
`iceoryx2==0.10.0`): it takes the place of `rotorsim controller` in a lockstep SITL run and
holds the vehicle where its first valid estimate puts it.

    rotorsim world worlds/hover.toml --instance demo &
    rotorsim estimator worlds/hover.toml --instance demo &
    python3 examples/python/hover_controller.py --instance demo --model-summary <(rotorsim check models/x_quad.urdf)

The vehicle's mass, inertia and allocation matrix come from `rotorsim check <model.urdf>`'s
output. Position PD → desired acceleration → thrust and attitude (geometric attitude control)
→ thrust and torques → rotor speeds through the inverse allocation. It exits after answering
the END tick.
"""

import argparse
import math
import sys

import rotorsim_peer as rp


def parse_check(text):
    """Mass (kg), inertia diagonal (kg m²), allocation rows A ([Fz; τx; τy; τz] = A ω²) and top
    speed (rad/s) from `rotorsim check <model.urdf>`."""
    lines = text.splitlines()
    mass = inertia = None
    top = []
    allocation = []
    for i, line in enumerate(lines):
        words = line.split()
        if words[:1] == ["mass"]:
            mass = float(words[1])
        elif words[:1] == ["inertia"]:
            rows = line.split("[[", 1)[1].rsplit("]]", 1)[0].split("], [")
            m = [[float(x) for x in r.split(",")] for r in rows]
            inertia = [m[0][0], m[1][1], m[2][2]]
        elif len(words) > 10 and words[0].isdigit() and words[1].startswith("rotor"):
            top.append(float(words[-2]))
        elif line.strip().startswith("allocation"):
            for row in lines[i + 1:i + 5]:
                allocation.append([float(x) for x in row.strip().strip("[]").split()])
    if mass is None or inertia is None or len(allocation) != 4 or not top:
        raise SystemExit("hover_controller: not the output of `rotorsim check <model.urdf>`")
    return mass, inertia, allocation, min(top)


def inverse(a):
    """Inverse of a square matrix (Gauss-Jordan with partial pivoting)."""
    n = len(a)
    m = [row[:] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        pivot = m[c][c]
        m[c] = [x / pivot for x in m[c]]
        for r in range(n):
            if r != c:
                f = m[r][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [row[n:] for row in m]


def rotation(q):
    """Rotation matrix body → world of w x y z."""
    w, x, y, z = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    return math.sqrt(sum(x * x for x in a))


class Hover:
    """Holds a point: position PD, geometric attitude control (Lee et al.) on SO(3)."""

    G = 9.80665

    def __init__(self, mass, inertia, allocation, top_speed):
        self.mass, self.inertia = mass, inertia
        self.mix = inverse(allocation)
        self.top_speed = top_speed
        self.hold = None
        self.yaw = 0.0

    def speeds(self, thrust, torque):
        wrench = [thrust] + list(torque)
        w2 = [sum(self.mix[i][j] * wrench[j] for j in range(4)) for i in range(4)]
        return [min(math.sqrt(max(x, 0.0)), self.top_speed) for x in w2]

    def update(self, e):
        if not e.health & rp.HEALTH_VALID:
            # Until the estimator is aligned: the hover thrust, level.
            return self.speeds(self.mass * self.G, [0.0, 0.0, 0.0])
        p, v = list(e.position_m), list(e.velocity_m_s)
        r = rotation(list(e.q_wxyz))
        if self.hold is None:
            self.hold = p
            self.yaw = math.atan2(r[1][0], r[0][0])
        kp, kd = 4.0, 3.0
        a = [kp * (h - x) - kd * u for h, x, u in zip(self.hold, p, v)]
        a[2] += self.G
        # Thrust along the body z axis; the desired z axis along the acceleration.
        z_d = [x / norm(a) for x in a]
        thrust = self.mass * sum(a[i] * r[i][2] for i in range(3))
        x_c = [math.cos(self.yaw), math.sin(self.yaw), 0.0]
        y_d = cross(z_d, x_c)
        y_d = [x / norm(y_d) for x in y_d]
        x_d = cross(y_d, z_d)
        rd = [[x_d[i], y_d[i], z_d[i]] for i in range(3)]
        # e_R = ½ vee(R_dᵀ R − Rᵀ R_d)
        m = [[sum(rd[k][i] * r[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        e_r = [0.5 * (m[2][1] - m[1][2]), 0.5 * (m[0][2] - m[2][0]), 0.5 * (m[1][0] - m[0][1])]
        w = list(e.angular_velocity_rad_s)
        wn, zeta = 12.0, 0.9
        torque = [j * (-wn * wn * er - 2 * zeta * wn * wi) for j, er, wi in zip(self.inertia, e_r, w)]
        return self.speeds(max(thrust, 0.0), torque)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", required=True)
    ap.add_argument("--vehicle", default="quad")
    ap.add_argument("--model-summary", required=True, help="a file with `rotorsim check <model.urdf>`'s output")
    ap.add_argument("--timeout", type=float, default=60.0, help="s without an estimate before giving up")
    args = ap.parse_args()
    with open(args.model_summary) as f:
        controller = Hover(*parse_check(f.read()))

    v = args.vehicle
    # The name rotorsim's own controller has: the world's reports name it as such.
    bus = rp.Bus(args.instance, "controller-" + v)
    estimates = bus.subscriber(v, "vehicle_state_estimate", rp.VehicleStateEstimate)
    clock = bus.subscriber(v, "clock", rp.Clock)
    woken = bus.listener(v, "wake_controller")
    motors = bus.publisher(v, "actuator_motors", rp.ActuatorMotors)
    wake_world = bus.notifier(rp.WORLD_SCOPE, "wake_world")

    end = None
    answered = -1
    silent = 0.0
    while end is None or answered < end:
        got = rp.wait(woken, 0.1)
        for c in rp.receive_all(clock, rp.Clock):
            if c.flags & rp.CLOCK_END:
                end = c.stamp.tick
        ests = rp.receive_all(estimates, rp.VehicleStateEstimate)
        if not ests and not got:
            silent += 0.1
            if silent > args.timeout:
                print("hover_controller: no estimate for %.0f s" % args.timeout, file=sys.stderr)
                return 1
            continue
        silent = 0.0
        for e in ests:
            cmd = rp.ActuatorMotors()
            cmd.stamp = e.stamp
            speeds = controller.update(e)
            for i, s in enumerate(speeds):
                cmd.control_rad_s[i] = s
            cmd.count = len(speeds)
            cmd.flags = rp.MOTORS_ARMED
            rp.send(motors, cmd)
            wake_world.notify()
            answered = e.stamp.tick
        # The END clock reaches this process after the estimate may have: look once more.
        for c in rp.receive_all(clock, rp.Clock):
            if c.flags & rp.CLOCK_END:
                end = c.stamp.tick
    print("hover_controller: answered ticks 0..%d" % answered)
    return 0


if __name__ == "__main__":
    sys.exit(main())
