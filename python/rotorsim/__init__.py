"""rotorsim: a deterministic multirotor simulator (Rust) from Python.

- ``World``: a world file (``World.load``), TOML text (``World.from_toml``) or a
  ``WorldBuilder`` (vehicle from URDF, obstacles, wind, events); ``WorldError`` carries the
  CLI's one-line message (``file:line: field: why``).
- ``Sim``: the physics, stepped ``n`` physics steps at a time (motor commands in, state and
  contact events out, snapshots); ``Runner``: the world side of a closed loop with every
  sensor, one control tick at a time.
- ``run``: a world flown in one process with the built-in estimator and controller, or with a
  Python controller in the loop.
- ``VecSim``: N copies stepped in parallel in Rust, batched numpy I/O, domain randomisation;
  the gymnasium environments (``rotorsim/Hover-v0``, ``rotorsim/Waypoints-v0``,
  ``rotorsim/Flip-v0``, registered on import) and ``rotorsim.envs.VecEnv`` run on it.
- ``batch``: the Monte-Carlo flips of ``rotorsim batch``, locally or on Ray.
"""

import json as _json
import os as _os

from ._rotorsim import (  # noqa: F401  (re-exported)
    STATE_COLUMNS,
    RunError,
    Runner,
    Sim,
    Snapshot,
    VecSim,
    World,
    WorldBuilder,
    WorldError,
    __version__,
)
from . import _rotorsim
from .batch import batch  # noqa: F401

__all__ = [
    "World",
    "WorldBuilder",
    "WorldError",
    "RunError",
    "Sim",
    "Snapshot",
    "Runner",
    "VecSim",
    "STATE_COLUMNS",
    "run",
    "batch",
    "RunResult",
    "data_path",
]


def data_path(*parts):
    """Path of a file shipped with the package (e.g. ``data_path("models", "x_quad.urdf")``)."""
    return _os.path.join(_os.path.dirname(__file__), "data", *parts)


class RunResult(dict):
    """The run's summary (a dict, as ``summary.json``); ``log`` holds the log's columns (a dict
    of float64 numpy arrays named as in ``log.csv``: one row per vehicle per control tick;
    ``vehicle`` is the vehicle's index) when the run was asked for it, else None."""

    def __init__(self, summary, log=None):
        super().__init__(summary)
        self.log = log


def run(world, estimator="ekf", controller="mission", *, log=False, log_path=None):
    """Flies ``world`` (a ``World`` or a path to a world file) to its end in one process.

    ``estimator``: ``"ekf"``, ``"dead-reckoning"`` or ``"ground-truth"``. ``controller``:
    ``"mission"`` (the world's mission with the iLQR flip), ``"clover"``, ``"hold"``, or a
    Python controller: a callable (or an object with ``update``) called every control tick
    with the estimate (a dict: ``vehicle``, ``tick``, ``t_s``, ``position_m``,
    ``velocity_m_s``, ``q_wxyz``, ``angular_velocity_rad_s`` as numpy arrays, world ENU / body
    FLU, plus the message's other fields) and returning the vehicle's rotor speed commands
    (rad/s, motor order). Stepping runs in Rust with the GIL released; an exception in the
    controller stops the run at the next control tick and is raised (the log up to then is
    written), and so does Ctrl-C (KeyboardInterrupt).

    Returns a ``RunResult``: the summary dict (``vehicles``, ``estimator``, ``flip``, ...) with
    the log's columns in ``.log`` if ``log``; ``log_path`` also writes log.csv there.
    """
    if not isinstance(world, World):
        world = World.load(_os.fspath(world))
    text, columns = _rotorsim.run(
        world, estimator, controller, log, None if log_path is None else _os.fspath(log_path)
    )
    return RunResult(_json.loads(text), columns)


from . import envs as _envs  # noqa: E402  (registers the gymnasium environments)

_envs.register_all()
