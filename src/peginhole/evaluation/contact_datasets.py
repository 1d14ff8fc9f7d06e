"""BC datasets of the contact path (EXP_6 and its naive twin), with the wrench in the state.

* ``contact_rollout`` (EXP_6): labels at contact states, which only physics produces.
  From ``contact_augment.n_starts`` training-stream start states, the contact skill
  (:class:`~peginhole.skill.contact.ContactSkill`) is rolled out in the cell under
  impedance control, each roll-out under errors of the cell drawn for it (hole-pose
  lateral error and tilt, state bias and noise: uniform magnitudes up to the maxima of
  ``contact_augment``, directions the episode's own), the executed action perturbed by
  Gaussian noise (DART, Laskey et al. 2017) while every visited observation is
  labelled with the skill's clean action. A state is what the policy will observe: the
  believed pose in Ĥ and the wrist sensor's wrench.
* DAgger datasets (``dagger_datasets``, Ross et al. 2011): the policies trained on a
  ``contact_rollout`` dataset drive the peg instead of the skill (the states a learner
  visits, off the skill's paths: a search that wanders, a peg that landed where the
  skill would not have put it), from training-stream states of their own under errors
  drawn the same way, and the skill labels every visited observation; the dataset
  aggregates the base's rows and these (:func:`dagger_dataset`).
* ``demo_full_step`` (the naive twin): the contact demonstrations' own frames, each
  labelled with a full step along the demonstrated path (as EXP_3's demonstrations
  are labelled with full steps towards their targets: a policy that copied the
  person's pace, 0.1 mm a step on the face and dwells of 0.3 s, could not finish in
  ``sim.max_steps``), the recorded tip wrench beside the pose;
  ``demo_per_frame``: the increment one control period later instead (the
  ``demo_per_frame`` rule of :mod:`peginhole.bc.datasets`).

Columns :data:`peginhole.schemas.BC_CONTACT_DATASET`. The roll-outs run on the
evaluation's engine (its worker processes keep their environments), hence this
module's place in the evaluation layer.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
from collections.abc import Sequence

import numpy as np
import pandas as pd

from peginhole import schemas
from peginhole.bc.datasets import full_step_dataset, per_frame_dataset
from peginhole.config import Cell, ContactAugmentParams, ControlParams, ErrorsParams
from peginhole.evaluation.runner import Controller, episode_seed
from peginhole.evaluation.states import episode_base_seed
from peginhole.evaluation.worker_cache import Pickled, cached
from peginhole.seeding import rng_for
from peginhole.skill.contact import ContactSkill

COLUMNS = schemas.BC_CONTACT_DATASET


def rollout_errors(cell: ErrorsParams, cfg: ContactAugmentParams, rng: np.random.Generator
                   ) -> ErrorsParams:
    """One roll-out's errors: the cell's, with the hole-pose and state errors drawn
    uniformly up to ``cfg``'s maxima (four draws, always made)."""
    lateral, tilt, bias, noise = rng.uniform(0.0, 1.0, 4)
    return dataclasses.replace(
        cell, hole_lateral_m=lateral * cfg.hole_lateral_max_m,
        hole_tilt_rad=tilt * cfg.hole_tilt_max_rad,
        state_bias_pos_m=bias * cfg.state_bias_max_m,
        state_noise_pos_m=noise * cfg.state_noise_max_m)


def _make_env(cell: Cell):
    from peginhole.sim.env import PegInHoleEnv

    return PegInHoleEnv(cell)


def _rollout(env, skill: ContactSkill, drivers: Sequence[Controller] | None, state: np.ndarray,
             start_id: int, errors: ErrorsParams, seed: int, stream: tuple[str, ...],
             noise: tuple[float, float]) -> list[tuple]:
    """One roll-out: rows ``(start_id, step, 0, obs (13,), label (6,))``, ``label`` the
    skill's action at ``obs``. The peg is driven by the skill plus Gaussian noise of
    standard deviations ``noise`` (m, rad; DART) when ``drivers`` is None, else by the
    policy ``drivers[start_id % len(drivers)]`` as it is. ``stream``: the set of
    :mod:`~peginhole.evaluation.states` and optionally its part, whose streams draw the
    noise and the reset seed."""
    which, *part = stream
    rng = rng_for(seed, f"{which}-noise", *part, start_id)
    obs, _ = env.reset(seed=episode_seed(episode_base_seed(seed, which, *part), start_id),
                       options={"initial_state": state, "errors": errors})
    driver = drivers[start_id % len(drivers)] if drivers else None
    if hasattr(driver, "reset"):
        driver.reset()
    rows, step = [], 0
    while True:
        label = skill.act(obs).action
        rows.append((start_id, step, 0, *obs[:13].tolist(), *label.tolist()))
        if driver is None:
            executed = label + np.concatenate([rng.normal(0.0, noise[0], 3),
                                               rng.normal(0.0, noise[1], 3)])
        else:
            executed = driver(obs)
        obs, _, terminated, truncated, _ = env.step(executed)
        step += 1
        if terminated or truncated:
            return rows


def _run_chunk(skill: Pickled, drivers: Pickled, cell: Pickled, items: Sequence[tuple],
               seed: int, stream: tuple[str, ...], noise: tuple[float, float]) -> list[tuple]:
    env = cached("envs", cell, _make_env)
    s = cached("controllers", skill, lambda x: x)
    d = cached("controllers", drivers, lambda x: x)
    return [row for start_id, state, errors in items
            for row in _rollout(env, s, d, state, start_id, errors, seed, stream, noise)]


def _labelled_rollouts(skill: ContactSkill, drivers: Sequence[Controller] | None,
                       states: np.ndarray, start_ids: Sequence[int], cell: Cell,
                       cfg: ContactAugmentParams, seed: int, stream: tuple[str, ...],
                       pool: cf.Executor, chunk: int) -> pd.DataFrame:
    """Roll-outs from ``states (S, 7)`` numbered ``start_ids``, every visited observation
    labelled by ``skill``; the errors, noise and reset seed of roll-out ``i`` from
    ``seed``, ``stream`` (a set name and optionally its part) and its number, so the rows
    do not depend on the engine or the chunking."""
    which, *part = stream
    items = [(int(i), np.asarray(s, float), rollout_errors(
        cell.errors, cfg, rng_for(seed, f"{which}-errors", *part, int(i))))
        for i, s in zip(start_ids, states, strict=True)]
    chunks = [items[i:i + chunk] for i in range(0, len(items), chunk)]
    task = (Pickled.of(skill), Pickled.of(tuple(drivers) if drivers else None), Pickled.of(cell))
    futures = [pool.submit(_run_chunk, *task, c, seed, stream,
                           (cfg.noise_pos_m, cfg.noise_rot_rad)) for c in chunks]
    try:
        rows = [row for f in futures for row in f.result()]
    finally:
        for f in futures:
            f.cancel()
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return df.astype({"start_id": np.int64, "step": np.int64, "copy": np.int64})


def contact_rollout_dataset(skill: ContactSkill, states: np.ndarray, cell: Cell,
                            cfg: ContactAugmentParams, seed: int, pool: cf.Executor,
                            chunk: int = 4) -> pd.DataFrame:
    """The ``contact_rollout`` dataset: roll-outs of ``skill`` from ``states (S, 7)`` (the
    believed start poses in Ĥ) in ``cell`` (a ``pose_wrench`` cell), on the open engine
    ``pool``, with DART noise on the executed action. The per-roll-out errors and noise
    come from ``seed`` and the start's index, so the dataset does not depend on the engine
    or the chunking."""
    return _labelled_rollouts(skill, None, states, range(len(states)), cell, cfg, seed,
                              ("contact-augment",), pool, chunk)


def dagger_dataset(skill: ContactSkill, policies: Sequence[Controller], base: pd.DataFrame,
                   states: np.ndarray, cell: Cell, cfg: ContactAugmentParams, seed: int,
                   part: str, pool: cf.Executor, chunk: int = 4) -> pd.DataFrame:
    """A DAgger round: ``base`` (a contact dataset, columns :data:`COLUMNS`) and the
    roll-outs of ``policies`` from ``states (S, 7)`` in ``cell``, roll-out ``i`` driven
    by ``policies[i % len(policies)]`` with no noise added, every visited observation
    labelled with ``skill``'s action. The new roll-outs are numbered after the base's
    (``start_id`` from ``max + 1``), so a split by roll-out keeps each whole; their
    errors and reset seeds come from ``seed`` and the ``contact-dagger`` set's part
    ``part`` (the dataset's name: one stream per dataset, as its states)."""
    if not policies:
        raise ValueError("dagger_dataset: no policies to roll out")
    first = int(base["start_id"].max()) + 1 if len(base) else 0
    new = _labelled_rollouts(skill, policies, states, range(first, first + len(states)),
                             cell, cfg, seed, ("contact-dagger", part), pool, chunk)
    return pd.concat([base[list(COLUMNS)], new], ignore_index=True)


def demo_wrench_dataset(poses: pd.DataFrame, period_s: float, control: ControlParams,
                        full_step: bool = True) -> pd.DataFrame:
    """The naive twin's dataset: the contact demonstrations' frames labelled by
    :func:`~peginhole.bc.datasets.full_step_dataset` (``full_step``) or
    :func:`~peginhole.bc.datasets.per_frame_dataset` (the increment one control period
    ``period_s`` on), with each frame's recorded tip wrench in H
    (:data:`~peginhole.schemas.WRENCH_H`) as the state's wrench."""
    df = (full_step_dataset(poses, control) if full_step
          else per_frame_dataset(poses, period_s, control))
    parts = []
    for k, (_, d) in enumerate(poses.groupby("demo", sort=True)):
        rows = df[df["start_id"] == k]
        w = d.sort_values("frame")[list(schemas.WRENCH_H)].to_numpy(dtype=float)
        parts.append(pd.DataFrame(w[rows["step"].to_numpy()], columns=list(schemas.BC_WRENCH),
                                  index=rows.index))
    return pd.concat([df, pd.concat(parts)], axis=1)[list(COLUMNS)]
