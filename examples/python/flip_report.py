"""The default world's 360° flip from Python: load, fly in one process, print the report.

    python examples/python/flip_report.py [worlds/default.toml]
"""

import sys

import rotorsim

world = rotorsim.World.load(sys.argv[1] if len(sys.argv) > 1 else "worlds/default.toml")
summary = rotorsim.run(world, estimator="ekf", controller="mission")
for flip in summary["flip"]:
    restab = flip["time_to_restabilise_s"]
    print(
        f"{flip['vehicle']} flip: completed {flip['completed']}, "
        f"altitude loss {flip['altitude_loss_m']:.3f} m, climb {flip['max_climb_m']:.2f} m, "
        f"max horizontal deviation {flip['max_horizontal_deviation_m']:.3f} m, "
        f"over-rotation {flip['over_rotation_deg']:.1f} deg, "
        f"re-stabilised {'never' if restab is None else f'{restab:.2f} s'} after 360 deg, "
        f"peak rate {flip['peak_rate_rad_s']:.1f} rad/s"
    )
ekf = summary["estimator"][0]
print(f"ekf position RMS {ekf['position_m']['rms']:.3f} m, attitude RMS {ekf['attitude_deg']['rms']:.2f} deg")
sys.exit(0 if summary["flip"] and summary["flip"][0]["completed"] else 1)
