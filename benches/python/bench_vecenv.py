"""Throughput of rotorsim's gymnasium vector environment on the hover task (1 kHz physics,
100 Hz control: one env step = 10 physics steps, no rendering), with 1, 64 and 1,024 copies,
the Python per-step overhead at 1 copy, and — in the same run, as ratios — the hover
environments of PyFlyt and gym-pybullet-drones (run under --peer-python, a venv of their own).

    .venv/bin/python benches/python/bench_vecenv.py [--seconds 3] [--peer-python /path/to/peers/bin/python]

Prints one line per figure and a JSON summary as the last line.
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

import rotorsim
from rotorsim.envs import HoverVecEnv

HERE = os.path.dirname(os.path.abspath(__file__))


def timed(step, seconds, per_call):
    """Calls step() for about `seconds`; returns items (per_call per call) per second."""
    step()  # warm-up
    n, t0 = 0, time.perf_counter()
    while True:
        step()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds and n >= 3:
            return n * per_call / dt, dt / n


def vector_env(n, seconds, policy):
    env = HoverVecEnv(n)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    hover = env.hover_action
    if policy == "random":
        def step():
            env.step(rng.uniform(-1.0, 1.0, hover.shape).astype(np.float32))
    else:
        noise = rng.uniform(-0.01, 0.01, (64,) + hover.shape).astype(np.float32)
        k = [0]

        def step():
            k[0] += 1
            env.step(hover + noise[k[0] % 64])
    return timed(step, seconds, n)


def raw_vecsim(n, seconds):
    world = rotorsim.envs.task_world("hover", (0.0, 0.0, 2.0))
    vs = rotorsim.VecSim(world, n)
    cmds = np.full((n, 4), world.vehicle_info(0)["hover_speed_rad_s"] * 1.001)
    return timed(lambda: vs.step(cmds), seconds, n)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--peer-python", default=None, help="python of a venv with PyFlyt / gym-pybullet-drones")
    a = ap.parse_args()
    out = {"load_average": os.getloadavg()[0]}
    for n in [1, 64, 1024]:
        rate, _ = vector_env(n, a.seconds, "hover")
        out[f"vecenv_hover_{n}"] = rate
        print(f"rotorsim VectorEnv hover, {n:>5} envs: {rate:>10,.0f} env-steps/s (near-hover policy)")
    for n in [1, 1024]:
        rate, _ = vector_env(n, a.seconds, "random")
        out[f"vecenv_random_{n}"] = rate
        print(f"rotorsim VectorEnv hover, {n:>5} envs: {rate:>10,.0f} env-steps/s (random policy, crashes and resets)")
    for n in [1, 64, 1024]:
        rate, _ = raw_vecsim(n, a.seconds)
        out[f"vecsim_{n}"] = rate
        print(f"rotorsim VecSim.step alone, {n:>5} copies: {rate:>10,.0f} env-steps/s (the Rust part)")
    env_us = 1e6 / out["vecenv_hover_1"]
    sim_us = 1e6 / out["vecsim_1"]
    out["python_overhead_us_1env"] = env_us - sim_us
    print(f"Python per-step overhead at 1 env: {env_us - sim_us:.1f} us ({env_us:.1f} us per env step, {sim_us:.1f} us in VecSim.step)")
    if a.peer_python:
        peer = subprocess.run(
            [a.peer_python, os.path.join(HERE, "peer_hover.py"), "--seconds", str(a.seconds)],
            capture_output=True,
            text=True,
        )
        # Only the peer script's own lines (pybullet prints progress junk).
        sys.stdout.write("".join(l + "\n" for l in peer.stdout.splitlines() if l.startswith(("PyFlyt", "gym-pybullet"))))
        if peer.returncode != 0:
            sys.stdout.write(peer.stderr[-2000:])
        for line in peer.stdout.splitlines():
            if line.startswith("{"):
                for k, v in json.loads(line).items():
                    out[k] = v
                    if k.endswith("_env_steps_per_s") and v:
                        name = k.replace("_env_steps_per_s", "")
                        out[f"ratio_1env_over_{name}"] = out["vecenv_hover_1"] / v
                        out[f"ratio_1024env_over_{name}"] = out["vecenv_hover_1024"] / v
                        print(f"rotorsim / {name}: {out['vecenv_hover_1'] / v:.1f}x at 1 env, {out['vecenv_hover_1024'] / v:.0f}x at 1,024 envs")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
