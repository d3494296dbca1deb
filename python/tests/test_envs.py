"""The gymnasium environments: the checker, a scripted and a random policy through the
vector environment with autoreset."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rotorsim  # noqa: F401  (registers the environments)

IDS = ["rotorsim/Hover-v0", "rotorsim/Waypoints-v0", "rotorsim/Flip-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_each_environment_passes_the_gymnasium_checker(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    assert np.array_equal(obs, again)
    assert env.action_space.shape == (4,)


def test_holding_hover_speed_at_the_target_earns_the_full_reward():
    env = gym.make("rotorsim/Hover-v0", task_kwargs={"start_spread_m": 0.0})
    env.reset(seed=0)
    a = env.unwrapped.hover_action
    total = 0.0
    for _ in range(100):
        obs, r, term, trunc, _ = env.step(a)
        total += r
        assert not term
    assert total == pytest.approx(100.0, abs=0.5)
    assert np.abs(obs[:3]).max() < 0.01


def test_the_vector_env_autoresets_and_a_random_policy_runs():
    n = 16
    venv = gym.make_vec("rotorsim/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=20)
    assert isinstance(venv.unwrapped, gym.vector.VectorEnv)
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (n, 17) and obs.dtype == np.float32
    venv.action_space.seed(1)
    ended = np.zeros(n, dtype=bool)
    just_done = np.zeros(n, dtype=bool)
    for t in range(45):
        obs, r, term, trunc, _ = venv.step(venv.action_space.sample())
        assert obs.shape == (n, 17) and r.shape == (n,)
        assert np.isfinite(obs).all() and np.isfinite(r).all()
        # A copy that ended at the previous step starts again now: reward 0, not done, near
        # the target (start spread 0.5 m per axis).
        assert (r[just_done] == 0.0).all()
        assert not (term | trunc)[just_done].any()
        assert (np.abs(obs[just_done, :3]) <= 0.5 + 1e-6).all()
        ended |= term | trunc
        just_done = term | trunc
        if t == 19:
            assert ended.all(), "every copy truncated or crashed within 20 steps"


def test_the_flip_and_waypoint_vector_envs_reward_their_task():
    flip = rotorsim.envs.FlipVecEnv(4)
    flip.reset(seed=0)
    # Differential thrust: rotors 1, 2 (left) fast, 0, 3 (right) slow: it rolls right.
    a = np.tile(np.array([-0.4, 0.4, 0.4, -0.4], dtype=np.float32), (4, 1))
    total = np.zeros(4)
    for _ in range(30):
        obs, r, term, trunc, _ = flip.step(a)
        total += r
    assert (obs[:, -1] > 0).all(), "the roll to the right is observed"
    wp = rotorsim.envs.WaypointsVecEnv(2)
    obs, _ = wp.reset(seed=0)
    assert np.linalg.norm(obs[:, :3], axis=1) == pytest.approx([2.0, 2.0], abs=0.2)
    assert abs(total).max() > 0.0


def test_domain_randomisation_and_noise_reach_the_environment():
    venv = rotorsim.envs.HoverVecEnv(8, randomize={"mass": 0.2, "wind_m_s": 1.0}, obs_noise=0.01)
    a, _ = venv.reset(seed=5)
    b, _ = venv.reset(seed=5)
    assert np.array_equal(a, b)
    p = venv._engine.sim.params()
    assert len(np.unique(p[:, 0])) == 8


def test_the_packaged_model_is_the_repositorys_reference_quad(repo):
    packaged = open(rotorsim.data_path("models", "x_quad.urdf"), "rb").read()
    assert packaged == (repo / "models" / "x_quad.urdf").read_bytes(), "copy models/x_quad.urdf to python/rotorsim/data/models/"
