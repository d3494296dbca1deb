"""rotorsim.batch reproduces `rotorsim batch` run for run, locally and on a local Ray cluster."""

import json
import subprocess

import pytest

import rotorsim

RUNS, SEED = 3, 4


def simulated(run):
    """A run's figures without the MPC solve times (wall-clock measurements)."""
    run = json.loads(json.dumps(run))
    if run.get("flip"):
        run["flip"]["timing"].pop("solve_time_median_us", None)
        run["flip"]["timing"].pop("solve_time_max_us", None)
    return run


@pytest.fixture(scope="module")
def cli_batch(repo, cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    subprocess.run(
        [cli, "--quiet", "batch", str(repo / "worlds" / "default.toml"), "--runs", str(RUNS), "--seed", str(SEED),
         "--controllers", "mission", "--run-dir", str(d)],
        check=True,
    )
    return json.loads((d / "batch.json").read_text())


def assert_same_runs(report, cli_report):
    assert [r["variation"] for r in report["runs"]] == [r["variation"] for r in cli_report["runs"]]
    for a, b in zip(report["runs"], cli_report["runs"]):
        assert simulated(a) == simulated(b)
    assert report["variations"] == cli_report["variations"]
    assert report["condition"] == cli_report["condition"]
    assert report["stats"][0]["success_rate"] == cli_report["stats"][0]["success_rate"]


def test_the_local_backend_reproduces_the_cli_run_for_run(repo, cli_batch):
    seen = []
    report = rotorsim.batch(
        repo / "worlds" / "default.toml", RUNS, SEED, controllers=["mission"], progress=lambda d, t: seen.append((d, t))
    )
    assert_same_runs(report, cli_batch)
    assert seen[-1] == (RUNS, RUNS)
    assert "mission" in report["table"]


def test_the_ray_backend_on_a_local_cluster_reproduces_the_cli_run_for_run(repo, cli_batch):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        seen = []
        report = rotorsim.batch(
            repo / "worlds" / "default.toml",
            RUNS,
            SEED,
            backend="ray",
            controllers=["mission"],
            chunk_size=2,
            progress=lambda d, t: seen.append((d, t)),
        )
    finally:
        ray.shutdown()
    assert_same_runs(report, cli_batch)
    assert seen[-1] == (RUNS, RUNS) and len(seen) == 2, "two chunks streamed back"


def test_bad_batch_options_are_value_errors(repo):
    w = repo / "worlds" / "default.toml"
    with pytest.raises(ValueError, match="hold"):
        rotorsim.batch(w, 1, controllers=["hold"])
    with pytest.raises(ValueError, match="mismatch"):
        rotorsim.batch(w, 1, mismatch=0.7)
    with pytest.raises(ValueError, match="no \\[vehicles.mission.flip\\]"):
        rotorsim.batch(repo / "worlds" / "hover.toml", 1)
    with pytest.raises(ValueError, match="backend"):
        rotorsim.batch(w, 1, backend="spark")
    with pytest.raises(ValueError, match="not one of default, gust-4"):
        rotorsim.batch(w, 1, condition="hurricane")
    with pytest.raises(rotorsim.WorldError, match="vehicle: .*nope.urdf"):
        rotorsim.batch(w, 1, vehicle=repo / "nope.urdf")


def test_a_named_condition_with_changes_matches_the_cli(repo, cli, tmp_path):
    args = ["--condition", "gust-4", "--wind", "0.5,0,0", "--runs", "2", "--seed", "2", "--controllers", "clover"]
    subprocess.run([cli, "--quiet", "batch", str(repo / "worlds" / "default.toml"), *args, "--run-dir", str(tmp_path)],
                   check=True, capture_output=True)
    cli_report = json.loads((tmp_path / "batch.json").read_text())
    report = rotorsim.batch(repo / "worlds" / "default.toml", 2, 2, controllers=["clover"], condition="gust-4",
                            wind_m_s=[0.5, 0.0, 0.0])
    assert report["condition"]["name"] == "gust-4-custom"
    assert_same_runs(report, cli_report)
