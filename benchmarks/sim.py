"""Benchmark the simulation: contact step rate, episode time, parallel throughput.

Prints:
* raw ``stepSimulation`` calls per second with the peg pressed into the bore;
* the wall time of one episode of the scripted reference controller (mean over
  ``--episodes``), and of a worst-case episode (``sim.max_steps`` steps pressed on
  the rim);
* the share of an episode spent outside ``stepSimulation`` (IK, control,
  observation, contact queries);
* throughput with 1 and 2 worker processes on the same states, their ratio, and
  the projected time of 3,500 episodes (the paper's 500 for five experiments plus
  two generalisation runs);
* a headless rendered frame, saved as PNG.

Usage: ``python benchmarks/sim.py [--episodes 200] [--frame benchmarks/output/sim_frame.png]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image
import numpy as np
import pybullet as pb

from peginhole.config import Params
from peginhole.sim.env import PegInHoleEnv
from peginhole.sim.runner import evaluate, evaluation_states, run_episode
from peginhole.sim.scripted import ScriptedController

DOWN = np.array([0.0, 0.0, -0.001, 0.0, 0.0, 0.0])


def contact_rate(env: PegInHoleEnv) -> float:
    env.reset(options={"initial_state": [0.0, 0.0, -0.0115, 1.0, 0.0, 0.0, 0.0]})
    for _ in range(3):
        env.step(DOWN)  # pressed on the bottom and the wall
    n = 2000
    start = time.perf_counter()
    for _ in range(n):
        pb.stepSimulation(physicsClientId=env._client)
    return n / (time.perf_counter() - start)


def episode_profile(env: PegInHoleEnv, states: np.ndarray) -> tuple[float, float]:
    """Mean episode wall time (s) and the share outside stepSimulation."""
    inside = 0.0
    original = pb.stepSimulation

    def timed(*args, **kwargs):
        nonlocal inside
        t = time.perf_counter()
        out = original(*args, **kwargs)
        inside += time.perf_counter() - t
        return out

    pb.stepSimulation = timed
    try:
        start = time.perf_counter()
        for i, s in enumerate(states):
            run_episode(env, ScriptedController(), s, i)
        total = time.perf_counter() - start
    finally:
        pb.stepSimulation = original
    return total / len(states), 1.0 - inside / total


def worst_case(env: PegInHoleEnv) -> float:
    env.reset(options={"initial_state": [0.0015, 0.0, 0.002, 1.0, 0.0, 0.0, 0.0]})
    start = time.perf_counter()
    for _ in range(env.sim.max_steps):
        *_, terminated, truncated, _ = env.step(DOWN)
        if terminated or truncated:
            break
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--frame", type=Path, default=Path("benchmarks/output/sim_frame.png"))
    args = parser.parse_args()
    params = Params()
    states = evaluation_states(params.base.seed, args.episodes, params.task_space)
    env = PegInHoleEnv(render_mode="rgb_array")
    print(f"raw stepSimulation in contact: {contact_rate(env):,.0f} steps/s "
          f"(dt {1e3 * env.sim.time_step_s:g} ms, {env.sim.solver_iterations} solver iterations)")
    mean, outside = episode_profile(env, states[: min(20, len(states))])
    print(f"scripted episode: {mean:.3f} s on average; {100 * outside:.0f}% outside "
          f"stepSimulation (IK, control, observation, contact queries)")
    print(f"worst case, {env.sim.max_steps} steps pressed on the rim: {worst_case(env):.2f} s")
    env.reset(options={"initial_state": states[0]})
    args.frame.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    frame = env.render()
    print(f"headless frame {frame.shape[1]}x{frame.shape[0]} in "
          f"{1e3 * (time.perf_counter() - start):.0f} ms -> {args.frame}")
    matplotlib.image.imsave(args.frame, frame)
    env.close()
    rates = {}
    for workers in (1, 2):
        start = time.perf_counter()
        evaluate(ScriptedController(), states, workers=workers, progress=False)
        rates[workers] = len(states) / (time.perf_counter() - start)
        print(f"{workers} worker(s): {rates[workers]:.2f} episodes/s over {len(states)} episodes")
    print(f"2 vs 1 workers: {rates[2] / rates[1]:.2f}x; 3,500 scripted episodes would take "
          f"{3500 / rates[2] / 60:.1f} min with 2 workers")


if __name__ == "__main__":
    main()
