"""Roll-out runner: evaluate a controller on K initial states across worker processes.

The controller is any picklable callable from the observation to a 6-number action;
an optional ``reset()`` is called at the start of each episode. The episodes run in
chunks on a roll-out engine (:mod:`peginhole.sim.executors`: a local process pool or
Dask). Each worker process builds an environment the first time a chunk needs it and
keeps it for the next chunks with the same environment keyword arguments (also those
of another evaluation). Every episode starts from a restored world and is reset with
its own seed, derived from the evaluation's base seed and the state id
(:func:`episode_seed`), so the per-episode perception errors and noise are the same
for every controller on the same state id, and the results are identical whatever
the engine, the worker count and the chunk size (tested).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import hashlib
import multiprocessing.util as mp_util
import os
import pickle
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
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


_WORKER: dict[str, OrderedDict[str, Any]] = {"envs": OrderedDict(), "controllers": OrderedDict()}
"""This process's environments and controllers, by the digest of their pickle."""
_FINALIZER = {"pid": 0}
_CHUNK_LOCK = threading.Lock()
WORKER_CACHE_SIZE = 4
"""Environments (and controllers) a worker process keeps, least recently used dropped."""


@dataclass(frozen=True)
class _Pickled:
    """An object pickled once in the parent, named by the SHA-256 of its pickle."""

    key: str
    data: bytes

    @classmethod
    def of(cls, obj: Any) -> _Pickled:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        return cls(hashlib.sha256(data).hexdigest(), data)


def _cached(kind: str, item: _Pickled, build: Callable[[Any], Any]) -> Any:
    """This process's object of ``item``, built from its pickle on first use."""
    cache = _WORKER[kind]
    if item.key in cache:
        cache.move_to_end(item.key)
        return cache[item.key]
    if _FINALIZER["pid"] != os.getpid():
        # pool and Dask workers end through multiprocessing, which skips atexit
        mp_util.Finalize(None, close_worker_cache, exitpriority=10)
        _FINALIZER["pid"] = os.getpid()
    while len(cache) >= WORKER_CACHE_SIZE:
        _, old = cache.popitem(last=False)
        if hasattr(old, "close"):
            old.close()
    cache[item.key] = build(pickle.loads(item.data))
    return cache[item.key]


def _make_env(env_kwargs: dict[str, Any]) -> Any:
    from peginhole.sim.env import PegInHoleEnv

    return PegInHoleEnv(**env_kwargs)


def close_worker_cache() -> None:
    """Close and forget this process's environments and controllers."""
    envs = list(_WORKER["envs"].values())
    for cache in _WORKER.values():
        cache.clear()
    for env in envs:
        env.close()


def _run_chunk(controller: _Pickled, env_kwargs: _Pickled,
               items: Sequence[tuple[int, np.ndarray]], trajectory: bool, seed: int):
    """Episodes of ``items`` ``[(state_id, state (7,))]``, in whatever process runs it.

    One chunk at a time in a process: a Dask worker with several threads would
    otherwise step one cached environment from two chunks at once.
    """
    with _CHUNK_LOCK:
        env = _cached("envs", env_kwargs, _make_env)
        policy = _cached("controllers", controller, lambda c: c)
        return [run_episode(env, policy, s, i, episode_seed(seed, i), trajectory)
                for i, s in items]


def _count_done(bar: tqdm, n: int, future: cf.Future) -> None:
    if not future.cancelled():
        bar.update(n)


def evaluate(controller: Controller, states: np.ndarray, env_kwargs: dict[str, Any] | None = None,
             workers: int | None = None, trajectories: bool = False, progress: bool = True,
             chunk: int = 4, seed: int = 0, executor: str = "process",
             scheduler: str | None = None, pool: cf.Executor | None = None,
             state_ids: Sequence[int] | None = None
             ) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """Run one episode per initial state ``states (K, 7)``.

    Parameters
    ----------
    controller : picklable callable observation → action (with optional ``reset()``).
    env_kwargs : keyword arguments of :class:`peginhole.sim.env.PegInHoleEnv`.
    workers : processes (default: all cores); with the process engine, 1 runs the
        episodes in this process.
    trajectories : also return the per-step observations (their pose part).
    chunk : episodes per task.
    seed : base seed of the per-episode reset seeds (:func:`episode_seed`); pass the
        project's ``base.seed`` so that every controller meets the same perception
        errors on the same state id.
    executor, scheduler : the roll-out engine, ``"process"`` or ``"dask"``, and the
        Dask scheduler's address (None: a local cluster of ``workers`` processes);
        :func:`peginhole.sim.executors.open_executor`. Opened for this call and
        shut down after it, unless ``pool`` is given.
    pool : an engine that is already open (``open_executor``), to share it between
        calls; ``workers``, ``executor`` and ``scheduler`` are then ignored.
    state_ids : ``(K,)`` the ids of ``states`` (default ``0 .. K-1``): a subset of a
        larger set of states keeps its ids, hence its episode seeds.

    Returns
    -------
    episodes : one row per state, :data:`EPISODE_COLUMNS`, ordered by ``state_id``.
    trajectories : :data:`TRAJECTORY_COLUMNS` rows, or None.

    The results do not depend on the engine, the worker count or ``chunk``: every
    episode restores the world and draws from its own seed.
    """
    if pool is None:
        from peginhole.sim.executors import open_executor

        with open_executor(executor, workers, scheduler) as own:
            return evaluate(controller, states, env_kwargs, trajectories=trajectories,
                            progress=progress, chunk=chunk, seed=seed, pool=own,
                            state_ids=state_ids)
    states = np.asarray(states, dtype=float)
    ids = range(len(states)) if state_ids is None else [int(i) for i in state_ids]
    if len(ids) != len(states):
        raise ValueError(f"state_ids: expected {len(states)} ids, found {len(ids)}")
    items = list(zip(ids, states, strict=True))
    chunks = [items[i:i + chunk] for i in range(0, len(items), chunk)]
    task = (_Pickled.of(controller), _Pickled.of(dict(env_kwargs or {})))
    bar = tqdm(total=len(items), disable=not progress, file=sys.stderr, unit="episode",
               mininterval=0.5 if sys.stderr.isatty() else 30.0)
    futures: list[cf.Future] = []
    try:
        for c in chunks:
            f = pool.submit(_run_chunk, *task, c, trajectories, seed)
            f.add_done_callback(functools.partial(_count_done, bar, len(c)))
            futures.append(f)
        done, _ = cf.wait(futures, return_when=cf.FIRST_EXCEPTION)
        for f in done:
            if f.cancelled() or f.exception() is not None:
                f.result()  # raises the task's error here
        results = [r for f in futures for r in f.result()]
    finally:
        for f in futures:  # after an error or an interrupt: nothing more to run
            f.cancel()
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
