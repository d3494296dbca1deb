"""The Python example peers against the real rotorsim (pytest): a lossless observer that joins
before `sitl` sees every tick exactly as the run logged it, and the Python hover controller
flies the hover world in lockstep in place of rotorsim's controller.

    python3 -m venv .venv && .venv/bin/pip install -r examples/python/requirements.txt
    .venv/bin/python -m pytest examples/python

The rotorsim binary is $ROTORSIM_BIN if set, else target/release/rotorsim, built here with
`cargo build --release` when missing.
"""

import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


@pytest.fixture(scope="session")
def rotorsim():
    exe = os.environ.get("ROTORSIM_BIN") or os.path.join(REPO, "target", "release", "rotorsim")
    if not os.path.exists(exe):
        subprocess.run(["cargo", "build", "--release", "--bin", "rotorsim"], cwd=REPO, check=True)
    return exe


@pytest.fixture
def scratch():
    d = tempfile.mkdtemp(prefix="rotorsim-py-")
    yield d
    shutil.rmtree(d, ignore_errors=True)


def hover_world(scratch, duration=4.0):
    """worlds/hover.toml, `duration` s long, with absolute model paths and a patient timeout."""
    with open(os.path.join(REPO, "worlds", "hover.toml")) as f:
        text = f.read()
    text = text.replace("duration = 10.0", "duration = %.1f" % duration)
    text = text.replace("command_timeout = 1.0", "command_timeout = 30.0")
    text = text.replace("../models/", os.path.join(REPO, "models") + "/")
    path = os.path.join(scratch, "hover.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def instance_id(tag):
    return "py%s%d" % (tag, os.getpid())


def shm_files(instance):
    return [n for n in os.listdir("/dev/shm") if n.startswith("rs_%s_" % instance)]


def python(script, *args):
    return subprocess.Popen(
        [sys.executable, os.path.join(HERE, script)] + list(args),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finish(proc, limit=300):
    try:
        out, err = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail("%s still running after %d s: %s" % (proc.args, limit, err))
    return proc.returncode, out, err


def log_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_a_lossless_observer_joining_first_sees_every_tick_as_logged(rotorsim, scratch):
    world = hover_world(scratch)
    inst = instance_id("obs")
    observed = os.path.join(scratch, "observed.csv")
    log = os.path.join(scratch, "log.csv")
    observer = python("observer.py", "--instance", inst, "--out", observed)
    time.sleep(1.0)  # the observer is in the instance before the run
    sitl = subprocess.run(
        [rotorsim, "sitl", world, "--instance", inst, "--observers", "1", "--lossless",
         "--no-record", "--quiet", "--log", log],
        capture_output=True, text=True, timeout=300,
    )
    assert sitl.returncode == 0, sitl.stderr
    code, out, err = finish(observer)
    assert code == 0, err
    seen = log_rows(observed)
    logged = log_rows(log)
    assert len(logged) == 1001, "4 s at 250 Hz and the final tick"
    assert [int(r["tick"]) for r in seen] == list(range(len(logged))), "every tick, in order, none lost"
    for s, l in zip(seen, logged):
        for a, b in [("px", "px"), ("py", "py"), ("pz", "pz"), ("est_pz", "est_pz"), ("cmd0", "cmd1"), ("cmd3", "cmd4")]:
            assert float(s[a]) == float(l[b]), "tick %s: %s %s != %s" % (l["tick"], a, s[a], l[b])
    assert not shm_files(inst), shm_files(inst)


def test_the_python_hover_controller_flies_the_hover_world_in_lockstep(rotorsim, scratch):
    world = hover_world(scratch, duration=6.0)
    inst = instance_id("ctl")
    log = os.path.join(scratch, "log.csv")
    summary = os.path.join(scratch, "model.txt")
    with open(summary, "w") as f:
        f.write(subprocess.run([rotorsim, "check", os.path.join(REPO, "models", "x_quad.urdf")],
                               capture_output=True, text=True, check=True).stdout)
    world_proc = subprocess.Popen([rotorsim, "world", world, "--instance", inst, "--quiet", "--log", log],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    estimator = subprocess.Popen([rotorsim, "estimator", world, "--instance", inst],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    controller = python("hover_controller.py", "--instance", inst, "--model-summary", summary)
    results = [finish(p) for p in (world_proc, estimator, controller)]
    for name, (code, _, err) in zip(("world", "estimator", "controller"), results):
        assert code == 0, "%s: %s" % (name, err)
    rows = log_rows(log)
    assert len(rows) == 1501, "6 s at 250 Hz and the final tick"
    worst = max(abs(float(r["pz"]) - 5.0) for r in rows)
    assert worst < 0.3, "holds 5 m through the push at 3 s (off by up to %.3f m)" % worst
    drift = max(abs(float(r["px"])) + abs(float(r["py"])) for r in rows[-250:])
    assert drift < 0.5, "back over its start after the push (%.3f m)" % drift
    assert all(float(r["cmd1"]) > 0 for r in rows), "the Python controller's commands were flown"
    assert not shm_files(inst), shm_files(inst)
