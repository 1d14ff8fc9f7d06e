"""The PyBullet environment: Gymnasium contract, determinism, physics validation (SPEC §5)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env
from scipy.spatial.transform import Rotation

import peginhole  # noqa: F401  (registers PegInHole-v0)
from peginhole.config import Params, PartsParams
from peginhole.parts import penetration
from peginhole.sim.env import PegInHoleEnv
from peginhole.sim.runner import evaluate, evaluation_states, write_results
from peginhole.sim.scripted import ScriptedController
from peginhole.task_space import R_ALIGNED, policy_state

pytestmark = pytest.mark.sim
DOWN = np.array([0.0, 0.0, -0.001, 0.0, 0.0, 0.0])
WALL_TOLERANCE_M = 1e-4
MOUTH_M = 1e-3
"""A peg that "cannot enter" stays within this of the mouth (the edges are rounded by the
0.1 mm collision margins of both shapes)."""


def _state(x=0.0, y=0.0, z=0.005, tilt_deg=0.0):
    R = Rotation.from_rotvec([np.radians(tilt_deg), 0.0, 0.0]).as_matrix() @ R_ALIGNED
    return policy_state(R[None], np.array([[x, y, z]]))[0]


def _push(env, state, steps=40, action=DOWN):
    """Constant action from ``state``; the final info and the worst geometric penetration."""
    env.reset(options={"initial_state": state})
    parts = PartsParams(peg_diameter_m=2 * env.peg_radius,
                        clearance_m=max(2 * (env.hole_radius - env.peg_radius), 1e-9),
                        depth_m=env.depth, peg_length_m=env.peg_length)
    worst = 0.0
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(action)
        R, p = env.peg_pose()
        worst = max(worst, float(penetration(R[None], p[None], parts)[0]))
        if terminated or truncated:
            break
    return info, worst


@pytest.fixture(scope="module")
def env():
    e = PegInHoleEnv()
    yield e
    e.close()


def test_make_by_registered_id_and_check_env():
    e = gym.make("peginhole:PegInHole-v0", peg_diameter=0.02, clearance=0.0004, depth=0.012)
    check_env(e.unwrapped, skip_render_check=False)
    obs, info = e.reset(seed=3, options={"initial_state": [0, 0, 0.005, 1, 0, 0, 0]})
    assert obs.dtype == np.float32
    assert obs.shape == (7,)
    np.testing.assert_allclose(obs[:3], [0, 0, 0.005], atol=1e-5)
    assert set(info) >= {"depth", "lateral_error", "tilt", "peak_force", "success",
                         "failure_reason"}
    e.close()


def test_same_seed_environments_step_identically():
    a, b = PegInHoleEnv(), PegInHoleEnv()
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    np.testing.assert_array_equal(oa, ob)
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 6)) * a.action_space.high
    for act in actions:
        ra, rb = a.step(act), b.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1:4] == rb[1:4]
    a.close()
    b.close()


def test_bad_initial_state(env):
    with pytest.raises(ValueError, match=r"initial_state.*expected 7 finite numbers"):
        env.reset(options={"initial_state": [0, 0, 0.005]})


def test_aligned_peg_inserts_fully(env):
    info, worst = _push(env, _state())
    assert info["success"]
    assert info["depth"] == pytest.approx(0.012, abs=5e-4)
    assert info["max_penetration"] <= WALL_TOLERANCE_M
    assert worst <= WALL_TOLERANCE_M


@pytest.mark.parametrize(("x", "y"), [(0.001, 0.0), (0.0, -0.0015), (0.003, 0.003)])
def test_offset_peg_without_lateral_correction_stays_on_the_rim(env, x, y):
    info, worst = _push(env, _state(x, y))
    assert not info["success"]
    assert info["depth"] < MOUTH_M
    assert info["max_penetration"] <= WALL_TOLERANCE_M
    assert worst <= WALL_TOLERANCE_M


@pytest.mark.parametrize("clearance", [0.0, -0.0001])
def test_zero_clearance_and_interference_cannot_enter(clearance):
    e = PegInHoleEnv(clearance=clearance)
    info, _ = _push(e, _state())
    e.close()
    print(f"clearance {1e3 * clearance:.1f} mm: depth {1e3 * info['depth']:.2f} mm, "
          f"contact penetration {1e3 * info['max_penetration']:.3f} mm")
    assert not info["success"]
    assert info["depth"] < MOUTH_M
    # an interference fit overlaps the wall by its radial interference before any force
    assert info["max_penetration"] - max(0.0, -0.5 * clearance) <= WALL_TOLERANCE_M


def test_rigidly_tilted_peg_jams_near_the_geometric_prediction(env):
    """5° tilt, 20 mm peg, 0.2 mm radial clearance: the tilted peg wedges at about 5.5 mm."""
    tilt = np.radians(5.0)
    D, d = 2 * env.hole_radius, 2 * env.peg_radius
    predicted = (D - d * np.cos(tilt)) / np.sin(tilt) * np.cos(tilt)  # tip depth at wedging
    info, worst = _push(env, _state(tilt_deg=5.0), steps=40)
    print(f"5° tilt: jammed at {1e3 * info['depth']:.2f} mm, geometry {1e3 * predicted:.2f} mm, "
          f"tilt held {np.degrees(info['tilt']):.2f}°")
    assert not info["success"]
    assert abs(info["depth"] - predicted) < 1e-3
    assert info["max_penetration"] <= WALL_TOLERANCE_M
    assert worst <= WALL_TOLERANCE_M


def test_runner_results_do_not_depend_on_worker_count(tmp_path):
    states = evaluation_states(Params().base.seed, 6, Params().task_space)
    one, traj1 = evaluate(ScriptedController(), states, workers=1, trajectories=True,
                          progress=False, chunk=2)
    two, traj2 = evaluate(ScriptedController(), states, workers=2, trajectories=True,
                          progress=False, chunk=2)
    assert one.equals(two)
    assert traj1.equals(traj2)
    assert list(one.state_id) == list(range(6))
    write_results(tmp_path / "eval", one, traj1)
    assert pd.read_parquet(tmp_path / "eval" / "episodes.parquet").equals(one)
    assert pd.read_parquet(tmp_path / "eval" / "trajectories.parquet").equals(traj1)


@pytest.mark.parametrize("diameter", [0.02, 0.015, 0.01])
def test_scripted_reference_controller_solves_the_task(diameter):
    params = Params()
    states = evaluation_states(params.base.seed, 200, params.task_space)
    episodes, _ = evaluate(ScriptedController(), states, {"peg_diameter": diameter},
                           progress=False)
    rate = episodes.success.mean()
    print(f"scripted controller, {1e3 * diameter:.0f} mm: {100 * rate:.1f}% of 200, failures "
          f"{episodes.failure_reason.value_counts().to_dict()}")
    assert rate >= 0.98
