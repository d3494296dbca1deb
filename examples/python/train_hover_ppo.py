"""Trains a hover policy with stable-baselines3 PPO on rotorsim's vector environment.

    pip install ./python stable-baselines3      # torch comes with it
    python examples/python/train_hover_ppo.py [--envs 64] [--steps 2000000]

Not run in CI (torch is large and training takes long); tests/test_envs.py drives the same
vector environment with random and scripted policies. The adapter below maps gymnasium's
VectorEnv (NEXT_STEP autoreset) onto SB3's VecEnv interface (reset in the same step, the
last observation in info["terminal_observation"]).
"""

import argparse

import numpy as np

import rotorsim
from rotorsim.envs import HoverVecEnv

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecMonitor


class RotorsimSB3(VecEnv):
    """SB3 VecEnv over rotorsim.envs.RotorsimVecEnv (one Rust batch, no per-env Python)."""

    def __init__(self, num_envs, seed=0):
        self.env = HoverVecEnv(num_envs, max_episode_steps=500)
        super().__init__(num_envs, self.env.single_observation_space, self.env.single_action_space)
        self._seed = seed
        self._actions = None

    def reset(self):
        obs, _ = self.env.reset(seed=self._seed)
        return obs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        e, rng = self.env._engine, self.env._np_random
        obs, reward, term, trunc = e.step(self._actions)
        obs = e.noisy(obs, rng)
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        idx = np.flatnonzero(done)
        if len(idx):
            for i in idx:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            e.reset(rng, idx)
            obs[idx] = e.noisy(e.observe(), rng)[idx]
        return obs, reward.astype(np.float32), done, infos

    def close(self):
        pass

    def get_attr(self, name, indices=None):
        return [getattr(self.env, name)] * len(self._indices(indices))

    def set_attr(self, name, value, indices=None):
        setattr(self.env, name, value)

    def env_method(self, name, *args, indices=None, **kwargs):
        return [getattr(self.env, name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--out", default="ppo_rotorsim_hover")
    a = ap.parse_args()
    env = VecMonitor(RotorsimSB3(a.envs))
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=4096, learning_rate=3e-4, gamma=0.99, verbose=1)
    model.learn(total_timesteps=a.steps)
    model.save(a.out)
    # Evaluate: mean reward per step over one episode of every copy (1.0 is a perfect hold).
    obs = env.reset()
    total = np.zeros(a.envs)
    for _ in range(500):
        action, _ = model.predict(obs, deterministic=True)
        obs, r, done, _ = env.step(action)
        total += r
    print(f"mean reward per step {total.mean() / 500:.3f} (1.0: a perfect hold); saved {a.out}.zip")


if __name__ == "__main__":
    print(f"rotorsim {rotorsim.__version__}")
    main()
