"""VecSim: N copies in parallel are N independent simulations, bit for bit."""

import numpy as np
import pytest

import rotorsim


@pytest.fixture
def world():
    return rotorsim.envs.task_world("hover", (0.0, 0.0, 2.0))


def test_parallel_copies_equal_separate_sims_bit_for_bit(world):
    n = 5
    vs = rotorsim.VecSim(world, n)
    sims = [rotorsim.Sim(world) for _ in range(n)]
    rng = np.random.default_rng(0)
    for _ in range(30):
        cmds = rng.uniform(1000.0, 1300.0, (n, 4))
        obs = vs.step(cmds)
        for i, s in enumerate(sims):
            s.set_motor_commands(0, cmds[i])
            s.step(vs.control_steps)
            assert np.array_equal(obs[i, :13], s.state_vector(0))
            assert np.array_equal(obs[i, 13:17], s.state(0)["rotor_speeds"])
    assert obs.shape == (n, 20) and obs.dtype == np.float64
    # Cumulative roll, contact and divergence after the rotor speeds.
    assert np.array_equal(obs[:, 17], vs.cumulative_roll())
    assert (obs[:, 18:] == 0.0).all()
    assert np.array_equal(vs.observe(), obs)


def test_a_task_step_in_rust_equals_a_sim_alone_and_the_numpy_formulas_bit_for_bit(world):
    # What the gymnasium environments step: normalised float32 actions to rotor commands, one
    # control tick, the float32 observation and the hover figures, all per copy in Rust.
    n, max_speed = 4, world.vehicle_info(0)["max_rotor_speed_rad_s"]
    vs = rotorsim.VecSim(world, n)
    sims = [rotorsim.Sim(world) for _ in range(n)]
    rng = np.random.default_rng(1)
    targets = rng.uniform(-1.0, 3.0, (n, 3))
    for _ in range(25):
        actions = rng.uniform(-1.2, 1.2, (n, 4)).astype(np.float32)
        obs, reward, dist, crashed, roll = vs.step_task(actions, targets, max_speed, roll_obs=True)
        cmds = (np.clip(actions.astype(np.float64), -1.0, 1.0) + 1.0) * (0.5 * max_speed)
        for i, s in enumerate(sims):
            s.set_motor_commands(0, cmds[i])
            s.step(vs.control_steps)
            raw = s.state_vector(0)
            speeds = np.asarray(s.state(0)["rotor_speeds"])
            want = np.concatenate([raw[:3] - targets[i], raw[3:], speeds * (1.0 / max_speed), [roll[i] / (2 * np.pi)]])
            assert np.array_equal(obs[i], want.astype(np.float32))
            e = np.linalg.norm(raw[:3] - targets[i])
            assert dist[i] == pytest.approx(e, rel=1e-15)
            hover = 1.0 - e - 0.1 * np.linalg.norm(raw[3:6]) - 0.05 * np.linalg.norm(raw[10:13])
            assert reward[i] == pytest.approx(hover, rel=1e-12, abs=1e-12)
            assert crashed[i] == (raw[2] < 0.1)
    assert obs.dtype == np.float32 and obs.shape == (n, 18)
    assert np.array_equal(roll, vs.cumulative_roll())
    again = vs.observe_task(targets, max_speed, roll_obs=True)
    assert all(np.array_equal(a, b) for a, b in zip(again, (obs, reward, dist, crashed, roll)))
    with pytest.raises(ValueError, match="actions"):
        vs.step_task(np.full((n, 4), np.nan, dtype=np.float32), targets, max_speed)
    with pytest.raises(ValueError, match="actions"):
        vs.step_task(np.zeros((n, 3), dtype=np.float32), targets, max_speed)
    with pytest.raises(ValueError, match="targets"):
        vs.step_task(np.zeros((n, 4), dtype=np.float32), np.zeros((n, 2)), max_speed)
    with pytest.raises(ValueError, match="max_speed"):
        vs.step_task(np.zeros((n, 4), dtype=np.float32), targets, 0.0)


def test_randomisation_is_per_copy_seeded_and_redrawn_at_reset(world):
    a = rotorsim.VecSim(world, 64, 7, mass=0.1, inertia=0.2, kf=0.05, wind_m_s=2.0)
    b = rotorsim.VecSim(world, 64, 7, mass=0.1, inertia=0.2, kf=0.05, wind_m_s=2.0)
    p = a.params()
    assert np.array_equal(p, b.params())
    assert np.all(np.abs(p[:, 0] - 1) <= 0.1) and np.all(np.abs(p[:, 1] - 1) <= 0.2)
    assert np.all(np.abs(p[:, 2] - 1) <= 0.05) and np.all(np.hypot(p[:, 3], p[:, 4]) <= 2.0)
    assert len(np.unique(p[:, 0])) == 64
    # A heavier copy sinks at the nominal hover speed, a lighter one climbs.
    hover = np.full((64, 4), world.vehicle_info(0)["hover_speed_rad_s"])
    for _ in range(50):
        obs = a.step(hover)
    heavy, light = np.argmax(p[:, 0] / p[:, 2]), np.argmin(p[:, 0] / p[:, 2])
    assert obs[heavy, 2] < 2.0 < obs[light, 2]
    a.reset([0, 1])
    q = a.params()
    assert not np.array_equal(q[:2], p[:2]) and np.array_equal(q[2:], p[2:])
    assert np.array_equal(a.observe()[0, :3], [0.0, 0.0, 2.0])


def test_reset_places_copies_and_bad_batches_are_value_errors(world):
    vs = rotorsim.VecSim(world, 3)
    state = np.zeros((2, 13))
    state[:, 6] = 1.0
    state[:, 0:3] = [[1.0, 2.0, 3.0], [-1.0, 0.0, 4.0]]
    vs.reset([2, 0], state, np.full((2, 4), 900.0))
    obs = vs.observe()
    assert np.array_equal(obs[2, :3], [1.0, 2.0, 3.0]) and np.array_equal(obs[0, :3], [-1.0, 0.0, 4.0])
    assert np.array_equal(obs[0, 13:17], np.full(4, 900.0))
    for bad, match in [
        (np.zeros((3, 3)), r"shape \(3, 4\)"),
        (np.zeros((3, 4), dtype=np.float32), "dtype float32"),
        (np.full((3, 4), np.nan), "must be finite"),
        (np.zeros(12), r"shape \(3, 4\)"),
    ]:
        with pytest.raises(ValueError, match=match):
            vs.step(bad)
    with pytest.raises(ValueError, match="out of range"):
        vs.reset([3])
    with pytest.raises(ValueError, match="mass"):
        rotorsim.VecSim(world, 2, mass=-0.1)
    # A column-sliced (non-contiguous) batch is accepted.
    big = np.full((3, 8), 1100.0)
    vs.step(big[:, ::2])


def test_a_flip_reads_a_cumulative_roll_of_two_pi(world):
    vs = rotorsim.VecSim(world, 2)
    state = np.zeros((2, 13))
    state[:, 2] = 50.0
    state[:, 6] = 1.0
    state[0, 10] = 2.0 * np.pi  # one turn per second about body x
    vs.reset([0, 1], state)
    w_h = world.vehicle_info(0)["hover_speed_rad_s"]
    for _ in range(25):  # 0.25 s
        vs.step(np.full((2, 4), w_h))
    roll = vs.cumulative_roll()
    assert roll[0] > 1.0 and abs(roll[1]) < 1e-9


def test_a_crash_sets_the_contact_flag(world):
    vs = rotorsim.VecSim(world, 2)
    state = np.zeros((1, 13))
    state[0, 2], state[0, 6] = 0.3, 1.0
    vs.reset([1], state)
    touched = np.zeros(2, dtype=bool)
    for _ in range(30):
        obs = vs.step(np.zeros((2, 4)))
        touched |= obs[:, 18] == 1.0
    assert touched.tolist() == [False, True]
    assert np.array_equal(vs.diverged(), [False, False])
