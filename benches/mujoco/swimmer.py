"""MuJoCo's rollout of a 5-joint swimmer with the ellipsoid fluid model, RK4 at 1 ms, for the
side-by-side comparison in the README's performance section (outside the test command).

    python3 -m venv /tmp/mj && /tmp/mj/bin/pip install mujoco==4.0.1 numpy
    /tmp/mj/bin/python benches/mujoco/swimmer.py [--instances 64] [--steps 2000] [--rounds 3]

Prints instance-steps/s for 1 and 2 threads (RK4, and Euler for reference). A swimmer: an
ellipsoid fore-body (0.25 x 0.04 x 0.05 m, neutrally buoyant) and a chain of five hinged links
about the vertical axis (the last a thin fin plate), each joint driven by a position servo
following a travelling sine, every body with MuJoCo's ellipsoid fluid model (added mass,
viscous and quadratic drag, lift) in water.
"""

import argparse
import time

import mujoco
import numpy as np
from mujoco import rollout

LINKS = 5


def model_xml(integrator: str) -> str:
    links = ""
    close = ""
    for i in range(LINKS):
        last = i == LINKS - 1
        size = "0.002 0.03 0.02" if last else "0.015 0.012 0.02"
        pos = "-0.25" if i == 0 else "-0.03"
        links += f"""
        <body name="link{i}" pos="{pos} 0 0">
          <joint name="j{i}" type="hinge" axis="0 0 1" damping="0.002" range="-0.6 0.6"/>
          <geom type="ellipsoid" pos="-0.015 0 0" size="{size}" density="1000"/>"""
        close += "\n        </body>"
    return f"""
<mujoco model="swimmer">
  <option timestep="0.001" integrator="{integrator}" density="1000" viscosity="1e-3" gravity="0 0 0"/>
  <default><geom fluidshape="ellipsoid" contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="head" pos="0 0 0">
      <freejoint/>
      <geom type="ellipsoid" size="0.125 0.02 0.025" density="1000"/>{links}{close}
    </body>
  </worldbody>
  <actuator>
    {"".join(f'<position joint="j{i}" kp="0.5" ctrlrange="-0.6 0.6"/>' for i in range(LINKS))}
  </actuator>
</mujoco>"""


def rate(integrator: str, instances: int, steps: int, threads: int, rounds: int) -> float:
    model = mujoco.MjModel.from_xml_string(model_xml(integrator))
    datas = [mujoco.MjData(model) for _ in range(threads)]
    state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    init = np.zeros((instances, state_size))
    for k in range(instances):
        mujoco.mj_resetData(model, datas[0])
        mujoco.mj_getState(model, datas[0], init[k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    t = np.arange(steps) * model.opt.timestep
    phase = np.arange(LINKS) * 0.8
    ctrl = 0.3 * np.sin(2 * np.pi * 1.0 * t[:, None] - phase[None, :])
    control = np.broadcast_to(ctrl, (instances, steps, LINKS)).copy()
    best = 0.0
    with rollout.Rollout(nthread=threads) as r:
        for _ in range(rounds):
            start = time.perf_counter()
            r.rollout([model] * instances, datas, init, control, nstep=steps)
            wall = time.perf_counter() - start
            best = max(best, instances * steps / wall)
    return best


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--instances", type=int, default=64)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    print(f"MuJoCo {mujoco.__version__}, {LINKS}-joint swimmer, ellipsoid fluid model, 1 ms step")
    for integrator in ["RK4", "Euler"]:
        for threads in [1, 2]:
            r = rate(integrator, a.instances, a.steps, threads, a.rounds)
            print(f"  {integrator:<5} {threads} thread(s): {r:.3e} instance-steps/s (best of {a.rounds})")


if __name__ == "__main__":
    main()
