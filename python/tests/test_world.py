"""Worlds from files, TOML text and code; errors carry the CLI's one-line message."""

import pickle
import subprocess

import pytest

import rotorsim


def test_a_world_file_loads_with_its_vehicles_and_timing(repo):
    w = rotorsim.World.load(repo / "worlds" / "default.toml")
    assert w.name == "default"
    assert w.vehicles == ["quad"]
    assert w.dt_s == 0.001
    assert w.duration_s == 20.0
    assert w.control_steps == 4
    info = w.vehicle_info("quad")
    assert info["mass_kg"] == pytest.approx(0.82)
    assert info["rotors"] == 4
    assert info["hover_speed_rad_s"] == pytest.approx((0.82 * 9.80665 / (4 * 1.48e-6)) ** 0.5)
    assert "default" in w.summary()


@pytest.mark.parametrize("name", ["negative_dt.toml", "event_unknown_vehicle.toml", "bad_model.toml"])
def test_a_bad_world_raises_the_same_one_line_message_as_the_cli(repo, cli, name):
    path = repo / "tests" / "data" / "bad" / name
    with pytest.raises(rotorsim.WorldError) as e:
        rotorsim.World.load(path)
    out = subprocess.run([cli, "check", str(path)], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip() == f"rotorsim: error: {e.value}"
    assert "\n" not in str(e.value)
    assert isinstance(e.value, ValueError)


def test_toml_text_errors_name_the_line_and_field():
    text = '[scenario]\nname = "x"\n[physics]\ndt = -1\n'
    with pytest.raises(rotorsim.WorldError, match=r"^<string>\.toml:4: physics\.dt"):
        rotorsim.World.from_toml(text)


def test_a_missing_file_is_a_world_error_naming_it(tmp_path):
    with pytest.raises(rotorsim.WorldError, match="nope.toml: cannot read"):
        rotorsim.World.load(tmp_path / "nope.toml")


def test_a_world_built_in_code_has_vehicle_obstacles_wind_and_events(repo):
    b = rotorsim.WorldBuilder("code", 0.001)
    b.seed(3).duration_s(2.0).control_rate_hz(100.0).wind_w([1.0, 0.0, 0.0])
    b.vehicle("quad", str(repo / "models" / "x_quad.urdf"), [0.0, 0.0, 1.0], hover=True, sensors="thesis")
    b.box_obstacle("wall", [0.2, 4.0, 3.0], [3.0, 0.0, 1.5])
    b.cylinder_obstacle("pillar", 0.3, 3.0, [-3.0, 0.0, 1.5])
    b.gust(0.5, [0.0, 2.0, 0.0], 0.5, profile="1-cos").push("quad", 1.0, [1.0, 0.0, 0.0], 0.2)
    b.motor_failure("quad", 2, 1.5)
    w = b.build()
    assert w.obstacles == ["wall", "pillar"]
    assert w.wind_w == [1.0, 0.0, 0.0]
    assert w.control_steps == 10
    assert w.seed == 3
    # After the failure at 1.5 s rotor 2 stops.
    s = rotorsim.Sim(w)
    s.step(1800)
    assert s.state(0)["rotor_speeds"][2] < 1.0


def test_builder_refusals_name_the_field(repo):
    b = rotorsim.WorldBuilder("code")
    with pytest.raises(rotorsim.WorldError, match="scenario.duration"):
        b.duration_s(-1.0).build()
    with pytest.raises(ValueError, match="no vehicle named"):
        rotorsim.WorldBuilder("x").push("ghost", 1.0, [1.0, 0.0, 0.0], 0.1)
    with pytest.raises(rotorsim.WorldError, match="missing.urdf"):
        rotorsim.WorldBuilder("x").vehicle("q", str(repo / "missing.urdf"), [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="position"):
        rotorsim.WorldBuilder("x").vehicle("q", str(repo / "models" / "x_quad.urdf"), [0.0, float("nan"), 1.0])


def test_a_world_variation_and_pickling(repo):
    w = rotorsim.World.load(repo / "worlds" / "hover.toml")
    assert w.with_seed(99).seed == 99
    back = pickle.loads(pickle.dumps(w))
    assert back.vehicles == w.vehicles and back.duration_s == w.duration_s
    t = rotorsim.World.from_toml((repo / "worlds" / "hover.toml").read_text(), repo / "worlds" / "hover.toml")
    assert pickle.loads(pickle.dumps(t)).name == "hover"
    b = rotorsim.WorldBuilder("code")
    built = b.vehicle("quad", str(repo / "models" / "x_quad.urdf"), [0.0, 0.0, 1.0]).build()
    with pytest.raises(TypeError, match="built in code"):
        pickle.dumps(built)
