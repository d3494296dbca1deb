"""The peers' hover environments, timed like bench_vecenv.py (random policy, resets included),
in a venv of their own (PyFlyt pins numpy 1.26):

    python3 -m venv /somewhere/peers && /somewhere/peers/bin/pip install PyFlyt==0.29.0
    # gym-pybullet-drones 2.x is not on PyPI: pip install --no-deps -e <clone> plus its deps
    /somewhere/peers/bin/python benches/python/peer_hover.py

Prints one line per environment and a JSON line (env-steps per second, None if missing).
"""

import argparse
import json
import time
import warnings

warnings.filterwarnings("ignore")


def timed(env, seconds):
    env.reset(seed=0)
    env.action_space.seed(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or n < 3:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args()
    out = {}
    try:
        import gymnasium
        import PyFlyt.gym_envs  # noqa: F401

        env = gymnasium.make("PyFlyt/QuadX-Hover-v4")
        out["pyflyt_quadx_hover_env_steps_per_s"] = timed(env, a.seconds)
        print(f"PyFlyt QuadX-Hover-v4 (240 Hz physics, 40 Hz agent): {out['pyflyt_quadx_hover_env_steps_per_s']:,.0f} env-steps/s")
    except Exception as e:  # noqa: BLE001  (a missing peer is reported, not fatal)
        out["pyflyt_quadx_hover_env_steps_per_s"] = None
        print(f"PyFlyt: not measured ({type(e).__name__}: {e})")
    try:
        from gym_pybullet_drones.envs.HoverAviary import HoverAviary

        env = HoverAviary()
        out["gym_pybullet_drones_hover_env_steps_per_s"] = timed(env, a.seconds)
        print(f"gym-pybullet-drones HoverAviary (240 Hz physics, 30 Hz control): {out['gym_pybullet_drones_hover_env_steps_per_s']:,.0f} env-steps/s")
    except Exception as e:  # noqa: BLE001
        out["gym_pybullet_drones_hover_env_steps_per_s"] = None
        print(f"gym-pybullet-drones: not measured ({type(e).__name__}: {e})")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
