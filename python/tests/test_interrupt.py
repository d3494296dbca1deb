"""Ctrl-C (SIGINT) stops a long call into Rust at once with a KeyboardInterrupt: a run, a
VecSim or Sim step, a local batch. Each runs in a subprocess of its own, interrupted once it
has started."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

PRELUDE = """
import sys
import numpy as np
import rotorsim
repo = sys.argv[1]
hover = open(repo + "/worlds/hover.toml").read().replace("duration = 10.0", "duration = 86400.0", 1)
world = rotorsim.World.from_toml(hover, repo + "/worlds/long-hover.toml")
"""

CASES = {
    "run": "rotorsim.run(world, controller='hold')",
    "vecsim": "vs = rotorsim.VecSim(world, 4)\nvs.step(np.full((4, 4), 1000.0), steps=10**9)",
    "sim": "s = rotorsim.Sim(world)\ns.step(10**9)",
    "batch": "rotorsim.batch(repo + '/worlds/default.toml', runs=10000, jobs=1, controllers=['clover'])",
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_ctrl_c_stops_a_long_call_with_a_keyboard_interrupt(case, repo):
    code = PRELUDE + "print('started', flush=True)\n" + CASES[case] + "\nprint('finished', flush=True)\n"
    p = subprocess.Popen(
        [sys.executable, "-c", code, str(repo)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "started", p.stderr.read()
        time.sleep(1.0)  # well inside the call (each would take hours)
        assert p.poll() is None, p.stderr.read()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode != 0
    assert "KeyboardInterrupt" in err and "Traceback" in err, err
    assert "finished" not in out
    assert "panicked" not in err
