"""Closed-loop runs: the built-in components, and a Python controller in the loop."""

import csv
import json
import math

import numpy as np
import pytest

import rotorsim


def test_the_default_flip_in_one_process_matches_the_golden_report(repo):
    s = rotorsim.run(repo / "worlds" / "default.toml")
    flip = s["flip"][0]
    golden = json.loads((repo / "tests" / "data" / "flip_default.json").read_text())
    for k, v in golden.items():
        if k == "timing":
            for t in ["mpc_solves", "iterations_median", "iterations_max"]:
                assert flip["timing"][t] == v[t]
        else:
            assert flip[k] == v, k
    assert s.log is None


def test_the_log_columns_are_the_log_csv(repo, tmp_path):
    path = tmp_path / "log.csv"
    s = rotorsim.run(repo / "worlds" / "hover.toml", controller="hold", log=True, log_path=path)
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(s.log["tick"]) == 2501
    for name, col in s.log.items():
        if name == "vehicle":
            assert set(col) == {0.0}
            continue
        for i in [0, 1234, 2500]:
            text = rows[i][name]
            assert (math.isnan(col[i]) and text == "") or col[i] == float(text), (name, i)
    assert s["vehicles"][0]["name"] == "quad"


class Hover:
    """A PD altitude and attitude hold written in Python: the thesis's iLQR could be here."""

    def __init__(self, world):
        info = world.vehicle_info(0)
        self.m = info["mass_kg"]
        self.kf = info["motor_constants"][0]
        self.target = np.array(info["position_w"])
        self.ticks = 0

    def update(self, est):
        self.ticks += 1
        p, v = est["position_m"], est["velocity_m_s"]
        q, w = est["q_wxyz"], est["angular_velocity_rad_s"]
        e = self.target - p
        # Desired acceleration (world) -> thrust and small tilt commands.
        acc = 2.0 * e - 2.5 * v
        thrust = self.m * (9.80665 + acc[2])
        # Body tilt: roll from -y acc, pitch from x acc (small angles, yaw held at 0).
        roll_d, pitch_d = -acc[1] / 9.80665, acc[0] / 9.80665
        roll = 2.0 * (q[0] * q[1] + q[2] * q[3])
        pitch = 2.0 * (q[0] * q[2] - q[3] * q[1])
        yaw = 2.0 * (q[0] * q[3] + q[1] * q[2])
        j = 0.045
        tx = j * (25.0 * (roll_d - roll) - 10.0 * w[0])
        ty = j * (25.0 * (pitch_d - pitch) - 10.0 * w[1])
        tz = j * (4.0 * -yaw - 4.0 * w[2])
        # x_quad, PX4 quad X order: 0 front-right CCW, 1 rear-left CCW, 2 front-left CW, 3 rear-right CW.
        # Reaction torque per thrust 0.0635 m: the CCW rotors turn the body clockwise.
        arm, kq = 0.15 / math.sqrt(2.0), 0.0635
        mix = np.array(
            [
                [1, 1, 1, 1],
                [-arm, arm, arm, -arm],
                [-arm, arm, -arm, arm],
                [-kq, -kq, kq, kq],
            ]
        )
        f = np.linalg.solve(mix, [thrust, tx, ty, tz])
        return np.sqrt(np.clip(f, 0.0, None) / self.kf)


def test_a_python_controller_flies_the_hover_world_in_lockstep(repo):
    world = rotorsim.World.load(repo / "worlds" / "hover.toml")
    ctl = Hover(world)
    s = rotorsim.run(world, controller=ctl, log=True)
    assert ctl.ticks == 2501, "called once per control tick"
    v = s["vehicles"][0]
    assert v["min_altitude_m"] > 4.5 and v["max_altitude_m"] < 5.5
    assert v["max_horizontal_excursion_m"] < 1.0
    # The log's commands are the controller's answers, varying with its feedback.
    assert np.std(s.log["cmd1"]) > 1.0
    assert s["estimator"][0]["position_m"]["rms"] < 0.5


def test_a_plain_callable_works_and_its_exception_stops_the_run_at_once(repo, tmp_path):
    world = rotorsim.World.load(repo / "worlds" / "hover.toml")
    calls = []

    def broken(est):
        calls.append(est["tick"])
        if est["tick"] == 10:
            raise RuntimeError("controller bug at tick 10")
        return np.full(4, world.vehicle_info(0)["hover_speed_rad_s"])

    with pytest.raises(RuntimeError, match="controller bug at tick 10"):
        rotorsim.run(world, controller=broken, log_path=tmp_path / "log.csv")
    assert calls[-1] == 10, "not called again after the exception"
    # The run stopped at once: its log (complete up to the stop) ends at the failing tick, not
    # at the world's end (2501 ticks).
    with open(tmp_path / "log.csv") as f:
        ticks = [int(r["tick"]) for r in csv.DictReader(f)]
    assert ticks == calls and len(calls) < 20
    with pytest.raises(ValueError, match="controller output for quad: expected 4 values"):
        rotorsim.run(world, controller=lambda est: [1.0, 2.0])
    with pytest.raises(ValueError, match="unknown controller"):
        rotorsim.run(world, controller="nope")
    with pytest.raises(ValueError, match="unknown estimator"):
        rotorsim.run(world, estimator="nope")
