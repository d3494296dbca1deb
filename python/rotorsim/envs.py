"""gymnasium environments on ``VecSim``: hover at a point, reach waypoints, flip 360°.

Every task runs the reference quad (``data/models/x_quad.urdf``, a copy of the repository's
``models/x_quad.urdf``) at 1 kHz physics and 100 Hz control: one environment step is 10
physics steps, stepped in Rust. The same vectorised task code serves the single environment
(``gymnasium.Env``, ``gymnasium.make("rotorsim/Hover-v0")``) and the vector environment
(``gymnasium.vector.VectorEnv``, ``gymnasium.make_vec("rotorsim/Hover-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` or ``HoverVecEnv(N)``): no per-environment Python.

**Observation** (float32, world ENU / body FLU, SI): position minus the task's target (3),
velocity (3), attitude quaternion w, x, y, z (4), body rates (3), rotor speeds divided by
the maximum speed (4); the flip task appends the cumulative roll divided by 2π (1).
``obs_noise`` adds zero-mean Gaussian noise of that standard deviation (in observation units)
to every component.

**Action** (float32, 4): normalised rotor speed commands in [-1, 1], motor order; -1 is 0
rad/s, +1 the maximum speed (2100 rad/s), linear between (hover is about -0.11).

**Reward** per step (dt = 0.01 s):

- hover: ``1 - |e_p| - 0.1 |v| - 0.05 |w|`` (e_p: position error, m; v, m/s; w, rad/s);
- waypoints: ``10 (d_prev - d) - 0.01``, +10 on reaching a waypoint (within 0.2 m); d the
  distance to the current waypoint;
- flip: while the cumulative roll is below 2π, ``roll progress (rad) - 0.1 |e_p|``; after it,
  the hover reward around the start point.

An episode **terminates** on a crash (altitude below 0.1 m or a contact), 3 m from the target
(hover, flip), a non-finite state, or (waypoints) the last waypoint reached; it is
**truncated** after ``max_episode_steps`` (default 500: 5 s; flip 300). Starts are drawn from
the environment's ``np_random`` (reset(seed=...)); ``randomize`` (dict: ``mass``, ``inertia``,
``kf`` half-widths, ``wind_m_s``) randomises each copy's physics at every reset.

The vector environment resets a finished copy at its next step (gymnasium's ``NEXT_STEP``
autoreset: that step returns the new episode's first observation, reward 0, and ignores the
copy's action).
"""

import math

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

CONTROL_RATE_HZ = 100.0
PHYSICS_DT_S = 0.001

_WORLD = """
[scenario]
name = "gym-{name}"
duration = 86400.0

[physics]
dt = {dt}
seed = 0

[sitl]
control_rate = {rate}

[ground]
height = 0.0
friction = 0.8

[[vehicles]]
name = "quad"
model = {urdf}
position = [{x}, {y}, {z}]
hover = true

# The tasks read the simulation's state, not these sensors; at most one message per tick.
[vehicles.sensors.imu]
rate = {rate}

[vehicles.sensors.esc]
rate = {rate}
"""


def task_world(name, start):
    """The world of a task: the reference quad hovering at ``start`` over the ground."""
    from . import World, data_path

    text = _WORLD.format(
        name=name,
        dt=PHYSICS_DT_S,
        rate=CONTROL_RATE_HZ,
        urdf='"x_quad.urdf"',
        x=float(start[0]),
        y=float(start[1]),
        z=float(start[2]),
    )
    # Named as a file beside the model, so the model path is relative to it.
    return World.from_toml(text, data_path("models", f"gym-{name}.toml"))


class Task:
    """Hover at ``target``: the base of the other tasks (vectorised over copies)."""

    name = "hover"
    extra_obs = 0
    default_steps = 500

    def __init__(self, target=(0.0, 0.0, 2.0), start_spread_m=0.5):
        self.target = np.asarray(target, dtype=np.float64)
        self.start = self.target
        self.start_spread_m = float(start_spread_m)
        self._targets = np.zeros((0, 3))

    def targets(self, n):
        """Where each copy should be now (n, 3; world ENU, m)."""
        if len(self._targets) != n:
            self._targets = np.tile(self.target, (n, 1))
        return self._targets

    def begin(self, rng, idx):
        """Start states (len(idx), 13) for copies ``idx``; task state is reset here too."""
        k = len(idx)
        s = np.zeros((k, 13))
        s[:, 0:3] = self.start + rng.uniform(-self.start_spread_m, self.start_spread_m, (k, 3))
        s[:, 6] = 1.0
        return s

    def reward(self, hover_reward, dist, roll, prev_roll, position):
        """Reward and termination of this step for every copy, from the step's hover reward
        and distance to the target (computed in Rust, ``VecSim.step_task``), the cumulative
        roll after and before the step, and ``position()`` (n, 3: where the copies are)."""
        return hover_reward, dist > 3.0


class WaypointTask(Task):
    """Fly through ``waypoints`` in order from ``start``."""

    name = "waypoints"
    default_steps = 1500

    def __init__(
        self,
        waypoints=((2.0, 0.0, 2.0), (2.0, 2.0, 2.0), (0.0, 2.0, 2.0), (0.0, 0.0, 2.0)),
        start=(0.0, 0.0, 2.0),
        radius_m=0.2,
        start_spread_m=0.1,
    ):
        super().__init__(start, start_spread_m)
        self.waypoints = np.asarray(waypoints, dtype=np.float64)
        self.radius_m = float(radius_m)
        self.index = np.zeros(0, dtype=np.int64)
        self.prev_dist = np.zeros(0)

    def targets(self, n):
        if len(self.index) != n:
            self.index = np.zeros(n, dtype=np.int64)
            self.prev_dist = np.full(n, np.nan)
        return self.waypoints[np.minimum(self.index, len(self.waypoints) - 1)]

    def begin(self, rng, idx):
        s = super().begin(rng, idx)
        if len(self.index) > 0:
            self.index[idx] = 0
            self.prev_dist[idx] = np.nan
        return s

    def reward(self, hover_reward, dist, roll, prev_roll, position):
        d = dist
        prev = np.where(np.isnan(self.prev_dist), d, self.prev_dist)
        r = 10.0 * (prev - d) - 0.01
        reached = d < self.radius_m
        r = r + 10.0 * reached
        self.index = self.index + reached
        done = self.index >= len(self.waypoints)
        # The next waypoint's distance starts the next progress term.
        if reached.any():
            nxt = self.waypoints[np.minimum(self.index, len(self.waypoints) - 1)]
            self.prev_dist = np.where(reached, np.linalg.norm(position() - nxt, axis=1), d)
        else:
            self.prev_dist = d
        return r, done | (d > 10.0)


class FlipTask(Task):
    """Roll 360° and come back to hover at the start point."""

    name = "flip"
    extra_obs = 1
    default_steps = 300

    def __init__(self, target=(0.0, 0.0, 3.0), start_spread_m=0.05):
        super().__init__(target, start_spread_m)

    def reward(self, hover_reward, dist, roll, prev_roll, position):
        flipping = prev_roll < 2.0 * math.pi
        progress = np.minimum(roll, 2.0 * math.pi) - np.minimum(prev_roll, 2.0 * math.pi)
        r = np.where(flipping, progress - 0.1 * dist, hover_reward)
        return r, dist > 3.0


class _Engine:
    """The task on a VecSim: actions to commands, observations, rewards, episode ends."""

    def __init__(self, task, num_envs, seed, obs_noise, max_episode_steps, randomize):
        from . import VecSim

        self.task = task
        self.world = task_world(task.name, task.start)
        info = self.world.vehicle_info(0)
        self.rotors = info["rotors"]
        self.max_speed = info["max_rotor_speed_rad_s"]
        self.hover_speed = info["hover_speed_rad_s"]
        self.sim = VecSim(self.world, num_envs, seed, **(randomize or {}))
        self.n = num_envs
        self.obs_noise = float(obs_noise)
        self.max_steps = int(max_episode_steps or task.default_steps)
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.roll = np.zeros(num_envs)
        obs_dim = 13 + self.rotors + task.extra_obs
        # Far beyond anything an episode reaches before it terminates (finite for the checker).
        high = np.full(obs_dim, 1e6, dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (self.rotors,), dtype=np.float32)

    def actions(self, action):
        a = np.asarray(action)
        if a.dtype != np.float32 and a.dtype != np.float64:
            a = a.astype(np.float64)
        return a.reshape(self.n, self.rotors)

    def hover_action(self):
        return np.full(self.rotors, 2.0 * self.hover_speed / self.max_speed - 1.0, dtype=np.float32)

    def reset(self, rng, idx):
        idx = np.asarray(idx, dtype=np.int64)
        self.task.targets(self.n)
        state = self.task.begin(rng, idx)
        speeds = np.full((len(idx), self.rotors), self.hover_speed)
        self.sim.reset([int(i) for i in idx], state, speeds)
        self.steps[idx] = 0
        self.roll[idx] = 0.0

    def observe(self):
        """The observation now (float32, n × obs), without noise."""
        return self.sim.observe_task(self.task.targets(self.n), self.max_speed, self.task.extra_obs > 0)[0]

    def noisy(self, obs, rng):
        if self.obs_noise > 0.0:
            obs += rng.normal(0.0, self.obs_noise, obs.shape).astype(np.float32)
        return obs

    def step(self, action):
        """One control tick of every copy; the per-copy work (actions to rotor commands, 10
        physics steps, observation, hover reward, distance, crash) is in Rust."""
        obs, hover_reward, dist, crashed, roll = self.sim.step_task(
            self.actions(action), self.task.targets(self.n), self.max_speed, self.task.extra_obs > 0
        )
        prev_roll = self.roll
        self.roll = roll
        reward, done = self.task.reward(hover_reward, dist, roll, prev_roll, lambda: self.sim.observe()[:, 0:3])
        terminated = done | crashed
        self.steps += 1
        truncated = (self.steps >= self.max_steps) & ~terminated
        if not np.isfinite(reward).all():
            reward = np.where(np.isfinite(reward), reward, -10.0)
        return obs, reward, terminated, truncated


class RotorsimEnv(gymnasium.Env):
    """One copy of a task (module docs). ``render_mode`` None only."""

    metadata = {"render_modes": [], "render_fps": CONTROL_RATE_HZ}

    def __init__(self, task=None, *, obs_noise=0.0, max_episode_steps=None, randomize=None, seed=0, render_mode=None):
        self._engine = _Engine(task or Task(), 1, seed, obs_noise, max_episode_steps, randomize)
        self.observation_space = self._engine.observation_space
        self.action_space = self._engine.action_space
        self.render_mode = render_mode

    @property
    def hover_action(self):
        """The action that holds every rotor at the hover speed."""
        return self._engine.hover_action()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._engine.reset(self.np_random, [0])
        return self._engine.noisy(self._engine.observe(), self.np_random)[0], {}

    def step(self, action):
        obs, r, term, trunc = self._engine.step(np.asarray(action)[None, :])
        obs = self._engine.noisy(obs, self.np_random)[0]
        return obs, float(r[0]), bool(term[0]), bool(trunc[0]), {}


class RotorsimVecEnv(VectorEnv):
    """``num_envs`` copies of a task stepped together in Rust (module docs)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self, num_envs, task=None, *, obs_noise=0.0, max_episode_steps=None, randomize=None, seed=0, render_mode=None
    ):
        self._engine = _Engine(task or Task(), num_envs, seed, obs_noise, max_episode_steps, randomize)
        self.num_envs = num_envs
        self.single_observation_space = self._engine.observation_space
        self.single_action_space = self._engine.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = render_mode
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._np_random = None

    @property
    def hover_action(self):
        """The actions (num_envs, rotors) that hold every rotor at the hover speed."""
        return np.tile(self._engine.hover_action(), (self.num_envs, 1))

    def reset(self, *, seed=None, options=None):
        if seed is not None or self._np_random is None:
            self._np_random, _ = gymnasium.utils.seeding.np_random(seed)
        self._engine.reset(self._np_random, np.arange(self.num_envs))
        self._autoreset[:] = False
        return self._engine.noisy(self._engine.observe(), self._np_random), {}

    def step(self, actions):
        if self._np_random is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        obs, reward, terminated, truncated = self._engine.step(actions)
        if self._autoreset.any():
            again = np.flatnonzero(self._autoreset)
            self._engine.reset(self._np_random, again)
            obs = self._engine.observe()
            reward[again] = 0.0
            terminated[again] = False
            truncated[again] = False
        self._autoreset = terminated | truncated
        return self._engine.noisy(obs, self._np_random), reward, terminated, truncated, {}


def _factory(task_cls, vector):
    def make(*args, **kwargs):
        task_kwargs = kwargs.pop("task_kwargs", None) or {}
        task = task_cls(**task_kwargs)
        if vector:
            return RotorsimVecEnv(*args, task=task, **kwargs)
        return RotorsimEnv(task=task, **kwargs)

    return make


HoverEnv = _factory(Task, False)
HoverVecEnv = _factory(Task, True)
WaypointsEnv = _factory(WaypointTask, False)
WaypointsVecEnv = _factory(WaypointTask, True)
FlipEnv = _factory(FlipTask, False)
FlipVecEnv = _factory(FlipTask, True)

ENV_IDS = {
    "rotorsim/Hover-v0": ("HoverEnv", "HoverVecEnv"),
    "rotorsim/Waypoints-v0": ("WaypointsEnv", "WaypointsVecEnv"),
    "rotorsim/Flip-v0": ("FlipEnv", "FlipVecEnv"),
}


def register_all():
    """Registers the environments with gymnasium (done on ``import rotorsim``)."""
    for env_id, (single, vector) in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=f"rotorsim.envs:{single}",
                vector_entry_point=f"rotorsim.envs:{vector}",
            )
