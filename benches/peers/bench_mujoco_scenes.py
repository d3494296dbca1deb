"""MuJoCo's C loop on the scenes of rotorsim's world-step benchmark (benches/world_step.rs),
to put beside it in the same run: CPU us per physics step, median of 5.

  flying            the reference quad hovering at 5 m (ground plane, contacts on)
  resting           on the ground, actuators off (MuJoCo keeps solving the contact)
  tumbling          at 1000 m, rotor commands changing every 4 steps (rollout, in C)
  flying_100_boxes  hovering at 1 m among a 10 x 10 grid of 1 m boxes 4 m apart
  vehicles_N        N quads hovering on a 3 m grid at 5 m (N = 1, 10, 100)

Integrator implicitfast (MuJoCo's recommended one; Euler is slower here), contacts on.
Run: /work/venvs/peers/bin/python benches/peers/bench_mujoco_scenes.py
"""
import statistics
import time

import numpy as np
import mujoco
from mujoco import rollout as mjrollout

from common import MASS, INERTIA, KF, KM, TAU_M, W_MAX, C_DRAG, DT, W_HOVER, ROTORS

NSTEP = 5000


def quad(k, x, y, z):
    fmax = KF * W_MAX ** 2
    sites = "".join(
        f'<site name="r{k}_{i}" pos="{rx:.9f} {ry:.9f} 0.02" size="0.01"/>'
        for i, (rx, ry, _) in enumerate(ROTORS))
    acts = "".join(
        f'<general name="m{k}_{i}" site="r{k}_{i}" dyntype="filterexact" dynprm="{TAU_M}" '
        f'gaintype="fixed" gainprm="1" biastype="none" gear="0 0 1 0 0 {s * KM / KF:.9f}" '
        f'ctrllimited="true" ctrlrange="0 {fmax:.6f}"/>'
        for i, (_, _, s) in enumerate(ROTORS))
    body = f"""
    <body name="quad{k}" pos="{x} {y} {z}">
      <freejoint/>
      <inertial pos="0 0 0" mass="{MASS}" diaginertia="{INERTIA[0]} {INERTIA[1]} {INERTIA[2]}"/>
      <geom type="box" size="0.1 0.1 0.03"/>
      <geom type="box" size="0.006 0.006 0.045" pos="0.07 0.07 -0.075"/>
      <geom type="box" size="0.006 0.006 0.045" pos="0.07 -0.07 -0.075"/>
      <geom type="box" size="0.006 0.006 0.045" pos="-0.07 0.07 -0.075"/>
      <geom type="box" size="0.006 0.006 0.045" pos="-0.07 -0.07 -0.075"/>
      {sites}
    </body>"""
    return body, acts


def model(positions, boxes=0):
    bodies, acts = zip(*(quad(k, *p) for k, p in enumerate(positions)))
    grid = "".join(
        f'<geom type="box" size="0.5 0.5 0.5" pos="{4.0 * ((k % 10) - 4.5)} {4.0 * ((k // 10) - 4.5)} 0.5"/>'
        for k in range(boxes))
    xml = f"""
<mujoco>
  <option timestep="{DT}" gravity="0 0 -9.81" integrator="implicitfast"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1"/>
    {grid}
    {''.join(bodies)}
  </worldbody>
  <actuator>{''.join(acts)}</actuator>
</mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    for k in range(len(positions)):
        m.dof_damping[6 * k:6 * k + 3] = C_DRAG
    return m


def per_step_us(m, prepare, run):
    times = []
    for _ in range(6):
        d = mujoco.MjData(m)
        prepare(d)
        t0 = time.process_time()
        run(d)
        times.append(time.process_time() - t0)
    return statistics.median(times[1:]) / NSTEP * 1e6


def hovering(w=W_HOVER):
    def prepare(d):
        d.act[:] = KF * w ** 2
        d.ctrl[:] = KF * w ** 2
    return prepare


def c_loop(m):
    return lambda d: mujoco.mj_step(m, d, nstep=NSTEP)


def main():
    rows = []
    m = model([(0.0, 0.0, 5.0)])
    rows.append(("flying", per_step_us(m, hovering(), c_loop(m))))
    m = model([(0.0, 0.0, 0.12)])
    rest = lambda d: (mujoco.mj_step(m, d, nstep=2000), None)
    rows.append(("resting", per_step_us(m, rest, c_loop(m))))
    m = model([(0.0, 0.0, 1000.0)])
    k = np.arange(NSTEP) // 4 * 4
    s = np.sin(k * 0.01)
    w = np.stack([1200 + 500 * s, 1200 - 500 * s, np.full(NSTEP, 1100.0), np.full(NSTEP, 1300.0)], axis=1)
    ctrl = (KF * w ** 2)[None]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS

    def tumble(d):
        x0 = np.zeros((1, mujoco.mj_stateSize(m, spec)))
        mujoco.mj_getState(m, d, x0[0], spec)
        mjrollout.rollout(m, d, x0, ctrl, nstep=NSTEP)
    rows.append(("tumbling (rollout)", per_step_us(m, hovering(), tumble)))
    m = model([(0.0, 0.0, 1.0)], boxes=100)
    rows.append(("flying_100_boxes", per_step_us(m, hovering(), c_loop(m))))
    for n in (1, 10, 100):
        side = int(np.ceil(np.sqrt(n)))
        m = model([(3.0 * (k % side), 3.0 * (k // side), 5.0) for k in range(n)])
        rows.append((f"vehicles_{n}", per_step_us(m, hovering(), c_loop(m))))
    print(f"mujoco {mujoco.__version__} (C loop, implicitfast, contacts on), CPU us per step, median of 5:")
    for name, us in rows:
        print(f"  {name:<20} {us:9.3f}")


if __name__ == "__main__":
    main()
