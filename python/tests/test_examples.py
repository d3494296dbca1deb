"""The Python examples run and check their own claims (exit 0)."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "script, expect",
    [
        ("flip_report.py", "quad flip: completed True, altitude loss 0.233 m, climb 0.86 m, max horizontal deviation 0.154 m"),
        ("package_hover_controller.py", "python controller: altitude"),
    ],
)
def test_an_example_runs_and_prints_its_figures(repo, script, expect):
    out = subprocess.run(
        [sys.executable, str(repo / "examples" / "python" / script)], cwd=repo, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert expect in out.stdout
    assert len((repo / "examples" / "python" / "flip_report.py").read_text().splitlines()) <= 30
