"""The physics from Python: commands in, state out, contacts, snapshots; bad input is a
ValueError, never a crash."""

import numpy as np
import pytest

import rotorsim

G = 9.80665


@pytest.fixture
def hover(repo):
    return rotorsim.World.load(repo / "worlds" / "hover.toml")


def test_hover_speed_holds_altitude_and_no_command_falls_as_free_fall(hover):
    s = rotorsim.Sim(hover)
    w_h = hover.vehicle_info(0)["hover_speed_rad_s"]
    s.set_motor_commands("quad", np.full(4, w_h))
    s.step(1000)
    st = s.state(0)
    assert s.tick == 1000 and s.time_s == pytest.approx(1.0)
    assert st["position_w"][2] == pytest.approx(5.0, abs=1e-6)
    assert np.allclose(st["rotor_speeds"], w_h)
    # All rotors off: after the motor lag, close to free fall (drag aside).
    s.set_motor_commands(0, np.zeros(4))
    s.step(500)
    st = s.state(0)
    assert st["velocity_w"][2] < -0.8 * G * 0.5 * 0.5
    assert s.state_vector(0).shape == (13,)
    assert rotorsim.STATE_COLUMNS[:3] == ["px", "py", "pz"]


@pytest.mark.parametrize(
    "commands, match",
    [
        (np.full(3, 100.0), "expected 4 values"),
        (np.full(4, 100, dtype=np.int64), "dtype int64, expected float64"),
        (np.full(4, 100.0, dtype=np.float32), "dtype float32, expected float64"),
        ([100.0, float("nan"), 0.0, 0.0], r"commands\[1\] = NaN"),
        ([100.0, float("inf"), 0.0, 0.0], "must be finite"),
        (np.zeros((2, 2)), "1-D float64"),
        ("fast", "1-D float64"),
    ],
)
def test_bad_commands_are_value_errors_and_change_nothing(hover, commands, match):
    s = rotorsim.Sim(hover)
    before = s.state(0)["motor_commands"].copy()
    with pytest.raises(ValueError, match=match):
        s.set_motor_commands(0, commands)
    assert np.array_equal(s.state(0)["motor_commands"], before)


def test_an_unknown_vehicle_is_a_value_error(hover):
    s = rotorsim.Sim(hover)
    for v in [1, -1, "ghost"]:
        with pytest.raises((ValueError, OverflowError)):
            s.state(v)
    with pytest.raises(ValueError, match="no vehicle named"):
        s.set_motor_commands("ghost", np.zeros(4))


def test_snapshot_and_restore_continue_bit_identically(hover):
    s = rotorsim.Sim(hover)
    s.set_motor_commands(0, np.array([1200.0, 1100.0, 1150.0, 1180.0]))
    s.step(300)
    snap = s.snapshot()
    s.step(700)
    a = s.state_vector(0)
    s.restore(snap)
    assert s.tick == 300
    s.step(700)
    assert np.array_equal(s.state_vector(0), a)
    other = rotorsim.Sim(rotorsim.World.load(hover.source.parent / "default.toml"))
    with pytest.raises(ValueError, match="cannot be restored"):
        other.restore(snap)


def test_a_vehicle_dropped_on_the_ground_reports_the_contact(hover):
    s = rotorsim.Sim(hover)
    s.set_state(0, [0.0, 0.0, 0.5])
    s.set_motor_commands(0, np.zeros(4))
    events = []
    for _ in range(100):
        s.step(10)
        events += s.contact_events()
    assert events, "the ground was hit"
    e = events[0]
    assert e["vehicle"] == "quad" and e["other"] == "ground"
    assert e["impulse"] > 0.0
    assert e["normal_w"][2] == pytest.approx(-1.0, abs=1e-6)
    assert s.state(0)["in_contact"] or abs(s.state(0)["velocity_w"][2]) < 0.05


def test_the_runner_gives_every_sensor_at_its_rate(hover):
    r = rotorsim.Runner(hover)
    seen = {k: 0 for k in ["imu", "baro", "mag", "gps", "range", "esc"]}
    w_h = hover.vehicle_info(0)["hover_speed_rad_s"]
    ticks = 250  # 1 s at 250 Hz
    for _ in range(ticks):
        f = r.frame(0)
        for k in seen:
            seen[k] += f[k] is not None
        assert f["odometry"]["position_m"][2] == pytest.approx(5.0, abs=0.05)
        r.apply(0, np.full(4, w_h))
        r.advance()
    assert r.tick == ticks
    # thesis preset: IMU 250 Hz, baro 50, mag 100, GPS 10 (delayed), rangefinder 50, ESC 250.
    assert seen["imu"] >= 249 and seen["esc"] >= 249
    assert 49 <= seen["baro"] <= 51 and 99 <= seen["mag"] <= 101 and 49 <= seen["range"] <= 51
    assert 8 <= seen["gps"] <= 11
    f = r.frame(0)
    # Hovering: the IMU's delta velocity over a tick is g dt upwards (body z).
    imu = f["imu"]
    dt = imu["integral_dt_ns"] * 1e-9
    assert imu["delta_velocity_m_s"][2] / dt == pytest.approx(G, abs=0.5)
    assert len(f["esc"]["rotor_speed_rad_s"]) == 4
    with pytest.raises(ValueError):
        r.apply(0, [1.0, 2.0])
