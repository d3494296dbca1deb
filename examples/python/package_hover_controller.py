"""A controller written in Python flies the hover world in lockstep through rotorsim.run:
called every control tick (250 Hz) with the EKF's estimate, it returns the rotor speeds.
Swap its update() for your own (e.g. the thesis's JAX iLQR) without touching Rust.

    python examples/python/package_hover_controller.py [worlds/hover.toml]
"""

import math
import sys

import numpy as np

import rotorsim


class Hover:
    """Position hold: PD on position -> tilt and thrust, PD on attitude -> torques, mixer."""

    def __init__(self, world):
        info = world.vehicle_info(0)
        self.m, self.kf = info["mass_kg"], info["motor_constants"][0]
        self.j = info["inertia_kg_m2"][0][0]
        self.target = np.array(info["position_w"])
        # PX4 quad X order: 0 front-right CCW, 1 rear-left CCW, 2 front-left CW, 3 rear-right CW;
        # x_quad: arm 0.15 m, reaction torque 0.0635 m per N of thrust.
        a, k = 0.15 / math.sqrt(2.0), 0.0635
        self.mix = np.array([[1, 1, 1, 1], [-a, a, a, -a], [-a, a, -a, a], [-k, -k, k, k]])

    def __call__(self, est):
        p, v = est["position_m"], est["velocity_m_s"]
        q, w = est["q_wxyz"], est["angular_velocity_rad_s"]
        acc = 2.0 * (self.target - p) - 2.5 * v
        thrust = self.m * (9.80665 + acc[2])
        roll, pitch = 2 * (q[0] * q[1] + q[2] * q[3]), 2 * (q[0] * q[2] - q[3] * q[1])
        yaw = 2 * (q[0] * q[3] + q[1] * q[2])
        torque = self.j * np.array(
            [
                25 * (-acc[1] / 9.80665 - roll) - 10 * w[0],
                25 * (acc[0] / 9.80665 - pitch) - 10 * w[1],
                -4 * yaw - 4 * w[2],
            ]
        )
        f = np.linalg.solve(self.mix, np.concatenate([[thrust], torque]))
        return np.sqrt(np.clip(f, 0.0, None) / self.kf)


world = rotorsim.World.load(sys.argv[1] if len(sys.argv) > 1 else "worlds/hover.toml")
summary = rotorsim.run(world, controller=Hover(world), log=True)
v = summary["vehicles"][0]
print(
    f"python controller: altitude {v['min_altitude_m']:.3f}..{v['max_altitude_m']:.3f} m, "
    f"max horizontal excursion {v['max_horizontal_excursion_m']:.3f} m over {summary['sim_time_s']:.1f} s "
    f"({summary['real_time_factor']:.0f}x real time)"
)
held = 4.5 < v["min_altitude_m"] and v["max_altitude_m"] < 5.5 and v["max_horizontal_excursion_m"] < 1.0
sys.exit(0 if held else 1)
