"""Wall time of a Monte-Carlo flip batch three ways on this machine: the CLI
(`rotorsim batch`), rotorsim.batch(backend="local") and rotorsim.batch(backend="ray") on a
local Ray cluster with every core — the overhead of going through Ray against a run's cost.
Also checks that the three give the same per-run figures.

    .venv/bin/python benches/python/bench_batch.py [--runs 200] [--seed 1]

Uses target/release/rotorsim (or ROTORSIM_BIN); prints one line per backend and JSON last.
"""

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time

import rotorsim

REPO = pathlib.Path(__file__).resolve().parents[2]


def simulated(runs):
    out = []
    for r in runs:
        r = json.loads(json.dumps(r))
        if r.get("flip"):
            r["flip"]["timing"].pop("solve_time_median_us", None)
            r["flip"]["timing"].pop("solve_time_max_us", None)
        out.append(r)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world", default=str(REPO / "worlds" / "default.toml"))
    a = ap.parse_args()
    cli = os.environ.get("ROTORSIM_BIN", str(REPO / "target" / "release" / "rotorsim"))
    out = {"runs": a.runs, "load_average": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run(
            [cli, "--quiet", "batch", a.world, "--runs", str(a.runs), "--seed", str(a.seed),
             "--controllers", "mission", "--run-dir", d],
            check=True,
        )
        out["cli_s"] = time.perf_counter() - t0
        cli_runs = json.loads(pathlib.Path(d, "batch.json").read_text())["runs"]
    print(f"rotorsim batch (CLI):     {out['cli_s']:.1f} s for {a.runs} flip runs")
    t0 = time.perf_counter()
    local = rotorsim.batch(a.world, a.runs, a.seed, controllers=["mission"])
    out["local_s"] = time.perf_counter() - t0
    print(f"rotorsim.batch local:     {out['local_s']:.1f} s")
    import ray

    t0 = time.perf_counter()
    ray.init(include_dashboard=False, log_to_driver=False)
    out["ray_init_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    remote = rotorsim.batch(a.world, a.runs, a.seed, backend="ray", controllers=["mission"])
    out["ray_s"] = time.perf_counter() - t0
    out["ray_cpus"] = ray.cluster_resources().get("CPU")
    ray.shutdown()
    print(f"rotorsim.batch ray:       {out['ray_s']:.1f} s (+ {out['ray_init_s']:.1f} s ray.init, {out['ray_cpus']:.0f} CPUs)")
    out["ray_over_local"] = out["ray_s"] / out["local_s"]
    out["ray_over_cli"] = out["ray_s"] / out["cli_s"]
    same = simulated(cli_runs) == simulated(local["runs"]) == simulated(remote["runs"])
    out["identical_runs"] = same
    print(f"ray / local {out['ray_over_local']:.2f}, ray / CLI {out['ray_over_cli']:.2f}; per-run figures identical: {same}")
    print(json.dumps(out))
    raise SystemExit(0 if same else 1)


if __name__ == "__main__":
    main()
