"""Roll-out runner: evaluate a controller on K initial states across worker processes.

The controller is any picklable callable from the observation to a 6-number action;
an optional ``reset()`` is called at the start of each episode. Each worker owns one
environment; every episode starts from a restored world and is reset with its own
seed, derived from the evaluation's base seed and the state id
(:func:`episode_seed`), so the per-episode perception errors and noise are the same
for every controller on the same state id and the results are identical whatever the
worker count (tested).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from peginhole.artifacts import atomic_files, write_table
from peginhole.config import TaskSpaceParams
from peginhole.seeding import rng_for
from peginhole.sim.env import EPISODE_FIELDS
from peginhole.task_space import peg_pose, policy_state, sample_task_space

EPISODE_COLUMNS = ("state_id", "episode_seed", *EPISODE_FIELDS)
"""Per-episode record: the state id, the episode's seed, then :data:`EPISODE_FIELDS`."""
TRAJECTORY_COLUMNS = ("state_id", "step", "px", "py", "pz", "qx", "qy", "qz", "qw")

Controller = Callable[[np.ndarray], np.ndarray]


def evaluation_states(seed: int, n: int, space: TaskSpaceParams) -> np.ndarray:
    """The seeded initial states ``(n, 7)`` every experiment is evaluated on."""
    R, p = peg_pose(sample_task_space(rng_for(seed, "evaluation-states"), n, space))
    return policy_state(R, p)


def episode_seed(seed: int, state_id: int) -> int:
    """The reset seed of episode ``state_id`` under the evaluation's base ``seed``."""
    return int(rng_for(seed, "episode", state_id).integers(2**63 - 1))


def run_episode(env: Any, controller: Controller, state: np.ndarray, state_id: int,
                seed: int, trajectory: bool = False) -> tuple[dict[str, Any], list[tuple]]:
    """One episode from ``state`` reset with ``seed``; the record and optional per-step rows.

    The record is the state id, the seed, and the last step's ``info`` values named by
    :data:`peginhole.sim.env.EPISODE_FIELDS`. Trajectory rows hold the pose part of the
    observation (the first 7 numbers).
    """
    if hasattr(controller, "reset"):
        controller.reset()
    obs, info = env.reset(seed=seed, options={"initial_state": state})
    rows = [(state_id, 0, *obs[:7].tolist())] if trajectory else []
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(controller(obs))
        steps += 1
        if trajectory:
            rows.append((state_id, steps, *obs[:7].tolist()))
        if terminated or truncated:
            break
    record = {"state_id": state_id, "episode_seed": seed,
              **{column: info[key] for column, key in EPISODE_FIELDS.items()}}
    return record, rows


_WORKER: dict[str, Any] = {}


def _init_worker(controller: Controller, env_kwargs: dict[str, Any]) -> None:
    from peginhole.sim.env import PegInHoleEnv

    _WORKER["env"] = PegInHoleEnv(**env_kwargs)
    _WORKER["controller"] = controller


def _run_chunk(items: Sequence[tuple[int, np.ndarray]], seed: int, trajectory: bool):
    return [run_episode(_WORKER["env"], _WORKER["controller"], s, i, episode_seed(seed, i),
                        trajectory) for i, s in items]


def evaluate(controller: Controller, states: np.ndarray, env_kwargs: dict[str, Any] | None = None,
             workers: int | None = None, trajectories: bool = False, progress: bool = True,
             chunk: int = 4, seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """Run one episode per initial state ``states (K, 7)``.

    Parameters
    ----------
    controller : picklable callable observation → action (with optional ``reset()``).
    env_kwargs : keyword arguments of :class:`peginhole.sim.env.PegInHoleEnv`.
    workers : processes (default: all cores); 1 runs in this process.
    trajectories : also return the per-step observations (their pose part).
    seed : base seed of the per-episode reset seeds (:func:`episode_seed`); pass the
        project's ``base.seed`` so that every controller meets the same perception
        errors on the same state id.

    Returns
    -------
    episodes : one row per state, :data:`EPISODE_COLUMNS`, ordered by ``state_id``.
    trajectories : :data:`TRAJECTORY_COLUMNS` rows, or None.
    """
    env_kwargs = dict(env_kwargs or {})
    workers = workers or os.cpu_count() or 1
    items = list(enumerate(np.asarray(states, dtype=float)))
    chunks = [items[i:i + chunk] for i in range(0, len(items), chunk)]
    bar = tqdm(total=len(items), disable=not progress, file=sys.stderr, unit="episode",
               mininterval=0.5 if sys.stderr.isatty() else 30.0)
    results = []
    if workers == 1:
        _init_worker(controller, env_kwargs)
        try:
            for c in chunks:
                results.extend(_run_chunk(c, seed, trajectories))
                bar.update(len(c))
        finally:
            _WORKER.pop("env").close()
    else:
        ctx = mp.get_context("fork")
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                                 initargs=(controller, env_kwargs)) as pool:
            futures = [pool.submit(_run_chunk, c, seed, trajectories) for c in chunks]
            for f in as_completed(futures):
                out = f.result()
                results.extend(out)
                bar.update(len(out))
    bar.close()
    episodes = pd.DataFrame([r for r, _ in results], columns=list(EPISODE_COLUMNS))
    episodes = episodes.sort_values("state_id", ignore_index=True)
    traj = None
    if trajectories:
        traj = pd.DataFrame([row for _, rows in results for row in rows],
                            columns=list(TRAJECTORY_COLUMNS))
        traj = traj.sort_values(["state_id", "step"], ignore_index=True)
    return episodes, traj


def write_results(folder: Path, episodes: pd.DataFrame,
                  trajectories: pd.DataFrame | None = None) -> None:
    """Write ``episodes.parquet`` (and ``trajectories.parquet``) into ``folder`` atomically."""
    with atomic_files(folder) as tmp:
        write_table(episodes, tmp / "episodes.parquet")
        if trajectories is not None:
            write_table(trajectories, tmp / "trajectories.parquet")
