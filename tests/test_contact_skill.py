"""The contact skill: its signals against closed forms, the face model against a known
relation, the stage rule, the knowledge action per stage, and its physics datasets."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pandas as pd
import pytest

from peginhole import schemas
from peginhole.config import ContactAugmentParams, ContactSkillParams, ObsMode
from peginhole.control.contact_controller import ContactController
from peginhole.errors import InputError
from peginhole.evaluation.contact_datasets import (
    contact_rollout_dataset,
    dagger_dataset,
    demo_wrench_dataset,
    rollout_errors,
)
from peginhole.evaluation.executors import open_executor
from peginhole.evaluation.states import draw_states
from peginhole.maths import se3
from peginhole.seeding import rng_for
from peginhole.skill.build import build_model
from peginhole.skill.contact import (
    APPROACH,
    BORE,
    FACE,
    TOUCH,
    ContactModel,
    ContactSkill,
    contact_stages,
    fit_contact_model,
    pressure_direction,
)
from peginhole.skill.knowledge import knowledge_action
from peginhole.stages.demos import run_demos
from peginhole.stages.features import run_features
from peginhole.stages.transforms import run_transforms

from conftest import small_params

PARAMS = small_params(demos={"n_demos": 4})
CFG = ContactSkillParams()
UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])  # quaternion x y z w of the peg pointing down


def _obs(p, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0), q=UPRIGHT):
    return np.array([*p, *q, *force, *torque], dtype=float)


# ---- signals -----------------------------------------------------------------------------

def test_pressure_direction_is_where_a_point_force_acts():
    """A force F = (0, 0, Fz) at c in the face plane has torque c × F about the tip; the
    direction recovered is c / |c|, for any Fz > 0 and any lateral force (it moves the
    torque's z component only)."""
    rng = np.random.default_rng(0)
    c = np.column_stack([rng.normal(size=(50, 2)) * 0.008, np.zeros(50)])
    F = np.column_stack([rng.normal(size=(50, 2)), rng.uniform(0.5, 30.0, 50)])
    tau = np.cross(c, F)
    got = pressure_direction(F, tau)
    want = c[:, :2] / np.linalg.norm(c[:, :2], axis=1, keepdims=True)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all(pressure_direction(np.array([[0.0, 0.0, -2.0]]), np.ones((1, 3))) == 0.0)
    assert np.all(pressure_direction(np.array([[0.0, 0.0, 2.0]]), np.zeros((1, 3))) == 0.0)


def test_stages_follow_the_rule():
    p = np.array([[0.0, 0.0, 0.01], [0.0, 0.0, 0.0001], [0.0, 0.0, 0.0], [0.0, 0.0, -0.001],
                  [0.0, 0.0, 0.005]])
    w = np.zeros((5, 6))
    w[2, 2] = w[4, 2] = 3.0
    w[0, 0] = 3.0  # a lateral force alone is not a face contact
    np.testing.assert_array_equal(contact_stages(p, w, CFG), [APPROACH, TOUCH, FACE, BORE, FACE])


# ---- the face model ------------------------------------------------------------------------

def _face_demos(gain_m: float, n: int, rng: np.random.Generator):
    """Pressed frames whose hole lies ``gain_m`` opposite the centre of pressure, plus
    noise; the wrench built so that ``pressure_direction`` returns the drawn u."""
    demos = []
    for _ in range(3):
        az = rng.uniform(0, 2 * np.pi, n)
        u = np.column_stack([np.cos(az), np.sin(az)])
        o = -gain_m * u + rng.normal(scale=1e-4, size=(n, 2))
        p = np.column_stack([-o, np.full(n, 1e-5)])  # the tip on the face, o = -p[:2]
        fz = rng.uniform(2.0, 6.0, n)
        c = 0.009 * u
        wrench = np.column_stack([np.zeros((n, 2)), fz, c[:, 1] * fz, -c[:, 0] * fz,
                                  np.zeros(n)])
        demos.append((p, wrench))
    return demos


def test_face_model_recovers_a_known_relation(tmp_path):
    rng = np.random.default_rng(1)
    model = fit_contact_model(_face_demos(0.0007, 400, rng), CFG, 0.01)
    assert model.n_frames == 1200
    assert model.n_demos == 3
    np.testing.assert_allclose(model.gain, -0.0007 * np.eye(2), atol=5e-5)  # o = -g u + e
    u = np.array([[1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_allclose(model.hole_offset(u), [[-0.0007, 0.0], [0.0, 0.0007]],
                               atol=1e-4)
    assert np.all(np.linalg.eigvalsh(model.offset_cov()) > 0)
    model.save(tmp_path / "face.json")
    back = ContactModel.load(tmp_path / "face.json")
    np.testing.assert_array_equal(back.mean, model.mean)
    np.testing.assert_array_equal(back.cov, model.cov)


def test_face_model_bad_input(tmp_path):
    p = np.zeros((5, 3))
    w = np.zeros((5, 6))
    w[:, 2] = 3.0
    with pytest.raises(InputError, match=r"demos\.parquet: face frames: expected at least 20"):
        fit_contact_model([(p, w)], CFG, 0.01, "demos.parquet")
    with pytest.raises(InputError, match="centre-of-pressure directions that vary"):
        fit_contact_model([(np.zeros((30, 3)), np.tile([0, 0, 3.0, 0.01, 0, 0], (30, 1)))],
                          CFG, 0.01, "demos.parquet")
    with pytest.raises(InputError, match=r"face\.json: file: expected a contact model"):
        ContactModel.load(tmp_path / "face.json")


# ---- the skill -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def skill(tmp_path_factory):
    """An approach ProMP from four synthetic demonstrations and a face model whose hole
    lies 0.7 mm opposite the centre of pressure."""
    tmp = tmp_path_factory.mktemp("contact")
    run_demos(PARAMS, tmp / "raw")
    run_transforms(PARAMS, tmp / "raw", tmp / "poses")
    run_features(PARAMS, tmp / "poses" / "poses.parquet", tmp / "features")
    table = pd.read_parquet(tmp / "features" / "geometric.parquet")
    approach = build_model(table, "geometric", PARAMS.align, PARAMS.models, PARAMS.method,
                           PARAMS.parts.depth_m)[1]
    face = fit_contact_model(_face_demos(0.0007, 200, np.random.default_rng(2)), CFG, 0.01)
    return ContactSkill(approach, face, PARAMS.method, CFG, PARAMS.control)


def test_approach_is_the_paper_knowledge_action(skill):
    obs = _obs([0.004, -0.002, 0.01])
    a = skill.act(obs)
    assert a.stage == APPROACH
    R = se3.quat_to_matrix(obs[None, 3:7])
    want = knowledge_action(skill.approach, R, obs[None, :3].copy(), PARAMS.method,
                            PARAMS.control).action[0]
    np.testing.assert_array_equal(a.action, want)


def test_touch_lands_and_the_approach_slows_near_the_face(skill):
    a = skill.act(_obs([0.001, 0.0, 0.0001]))
    assert a.stage == TOUCH
    np.testing.assert_allclose(a.action, [0, 0, -CFG.hop_descent_m, 0, 0, 0])
    near = skill.act(_obs([0.0, 0.0, 0.001]))  # upright: the lowest point is the tip
    assert near.stage == APPROACH
    assert near.action[2] >= -max(CFG.touch_step_m, CFG.descent_gain * 0.001) - 1e-12


def test_face_hops_towards_the_expected_hole(skill):
    """Pressed with the centre of pressure on +x: the hole is expected on -x; the step
    is the hop length; more force than the press lifts, less lowers; no rotation."""
    c = np.array([0.009, 0.0, 0.0])
    for fz, up in ((6.0, True), (1.2, False)):
        force = np.array([0.0, 0.0, fz])
        a = skill.act(_obs([0.001, 0.0, 0.0], force, np.cross(c, force)))
        assert a.stage == FACE
        assert a.action[0] == pytest.approx(-CFG.hop_step_m, rel=0.05)
        assert abs(a.action[1]) < 0.1 * CFG.hop_step_m
        assert bool(a.action[2] > 0) == up
        np.testing.assert_array_equal(a.action[3:], 0.0)


def test_bore_descends_compliantly_and_stops_short(skill):
    depth = skill.approach.depth
    a = skill.act(_obs([0.0, 0.0, -0.003], (0.5, 0.0, 0.0), (0.0, 0.01, 0.0)))
    assert a.stage == BORE
    # eased by the 0.5 N contact force: 1 - 0.5 / 15 of a full step
    assert a.action[2] == pytest.approx(-CFG.bore_step_m * (1 - 0.5 / CFG.bore_force_n),
                                        rel=1e-3)
    stopped = skill.act(_obs([0.0, 0.0, -0.003], (0.0, 0.0, CFG.bore_force_n)))
    assert stopped.action[2] == 0.0
    assert a.action[0] == pytest.approx(CFG.lateral_admittance_m_per_n * 0.5, rel=1e-3)
    assert a.action[4] == pytest.approx(CFG.rot_admittance_rad_per_nm * 0.01)
    z = -(depth - CFG.stop_short_m) + 0.0001
    assert skill.act(_obs([0.0, 0.0, z])).action[2] == pytest.approx(-0.0001)
    assert skill.act(_obs([0.0, 0.0, z - 0.0002])).action[2] == 0.0


@pytest.mark.parametrize(("depth", "rim", "force", "moved"), [
    (0.001, (-0.009, 0.0), (0.0, 0.0, 8.0), (1.0, 0.0)),    # just inside the mouth, a rim
    (0.001, (0.0, 0.009), (1.0, -2.0, 8.0), (0.0, -1.0)),   # on the face: step away from it
    (0.001, (-0.005, 0.0), (0.0, 0.0, 8.0), None),   # the centre well inside the rim
    (0.004, (-0.009, 0.0), (0.0, 0.0, 8.0), None),   # deeper than mouth_depth_m
    (0.001, (-0.009, 0.0), (0.0, 0.0, 0.4), None),   # below the contact threshold
    (0.001, (-0.009, 0.0), (6.0, 6.0, 8.0), None),   # nearer horizontal: a wall's push
])
def test_bore_steps_away_from_a_rim_resting_on_the_face(skill, depth, rim, force, moved):
    assert (np.hypot(*rim) > CFG.mouth_lever_fraction * skill.face.peg_radius_m) == (
        np.hypot(*rim) > 0.007)
    # a point force at the rim, as the face pushes a rim resting on it
    force = np.array(force)
    torque = np.cross([*rim, 0.0], force)
    a = skill.act(_obs([0.0, 0.0, -depth], force, torque))
    off = dataclasses.replace(skill, cfg=dataclasses.replace(CFG, mouth_step_m=0.0))
    b = off.act(_obs([0.0, 0.0, -depth], force, torque))
    assert a.stage == b.stage == BORE
    np.testing.assert_allclose(a.action[2:], b.action[2:])  # the rule moves only x, y
    step = CFG.mouth_step_m * np.array(moved if moved else (0.0, 0.0))
    np.testing.assert_allclose(a.action[:2] - b.action[:2], step, atol=1e-12)


def test_controller_needs_the_wrench_and_pickles(skill):
    ctrl = ContactController(skill)
    with pytest.raises(ValueError, match="needs the pose_wrench observation"):
        ctrl(np.zeros(7))
    obs = _obs([0.0, 0.0, 0.01])
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(ctrl))(obs), ctrl(obs))


# ---- its datasets ------------------------------------------------------------------------

def test_rollout_errors_are_uniform_up_to_the_maxima():
    cfg = ContactAugmentParams()
    drawn = [rollout_errors(PARAMS.errors, cfg, rng_for(0, "e", i)) for i in range(300)]
    lateral = np.array([e.hole_lateral_m for e in drawn])
    assert lateral.max() <= cfg.hole_lateral_max_m
    assert lateral.mean() == pytest.approx(cfg.hole_lateral_max_m / 2, rel=0.1)
    assert max(e.hole_tilt_rad for e in drawn) <= cfg.hole_tilt_max_rad
    assert all(e.grasp_lateral_m == PARAMS.errors.grasp_lateral_m for e in drawn)


def test_rollouts_do_not_depend_on_the_engine(skill):
    """Two roll-outs from validation states, in this process and on two workers: the same
    rows; every state has the wrench, every label is a clipped action."""
    cfg = dataclasses.replace(ContactAugmentParams(), n_starts=2)
    cell = dataclasses.replace(PARAMS.cell("impedance").with_value("sim.max_steps", 40),
                               obs_mode=ObsMode.POSE_WRENCH)
    states = draw_states(PARAMS.base.seed, "validation", 2, PARAMS.task_space)
    frames = []
    for workers in (1, 2):
        with open_executor("process", workers) as pool:
            frames.append(contact_rollout_dataset(skill, states, cell, cfg, 7, pool, chunk=1))
    pd.testing.assert_frame_equal(frames[0], frames[1])
    df = frames[0]
    assert list(df.columns) == list(schemas.BC_CONTACT_DATASET)
    assert sorted(df["start_id"].unique()) == [0, 1]
    assert np.abs(df[list(schemas.BC_ACTION[:3])].to_numpy()).max() <= PARAMS.control.max_step_m
    assert np.isfinite(df[list(schemas.BC_WRENCH)].to_numpy()).all()


class _Sideways:
    """A stand-in policy: 0.5 mm a step along x (sign ``sign``), nothing else."""

    def __init__(self, sign: float):
        self.sign = sign

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.array([self.sign * 0.0005, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_dagger_rows_follow_the_policy_and_carry_the_skills_labels(skill):
    """A DAgger round: the base's rows first and unchanged; the new roll-outs numbered
    after them, roll-out i driven by policy i mod 2 (here policies that only slide
    sideways, which the skill never does, so the path shows who drove; numbered from 3,
    so the roll-out's number, not its place in the round, picks the policy), every
    visited observation labelled with what the skill does there; the same rows on one
    worker and on two, other rows for another dataset's part."""
    cfg = ContactAugmentParams()
    cell = dataclasses.replace(PARAMS.cell("impedance").with_value("sim.max_steps", 12),
                               obs_mode=ObsMode.POSE_WRENCH)
    states = draw_states(PARAMS.base.seed, "validation", 3, PARAMS.task_space)
    with open_executor("process", 1) as pool:  # 3 base roll-outs: the new ones start odd
        base = contact_rollout_dataset(skill, states, cell, cfg, 7, pool)
    drivers = [_Sideways(1.0), _Sideways(-1.0)]
    frames = []
    for workers, part in ((1, "a"), (2, "a"), (1, "b")):
        with open_executor("process", workers) as pool:
            frames.append(dagger_dataset(skill, drivers, base, states, cell, cfg, 7, part,
                                         pool, chunk=1))
    pd.testing.assert_frame_equal(frames[0], frames[1])
    new_b = frames[2].iloc[len(base):]  # another dataset's part: other errors and noise
    assert not np.allclose(frames[0].iloc[len(base):]["s_px"], new_b["s_px"])
    df = frames[0]
    assert list(df.columns) == list(schemas.BC_CONTACT_DATASET)
    pd.testing.assert_frame_equal(df.iloc[:len(base)], base)
    new = df.iloc[len(base):]
    assert sorted(new["start_id"].unique()) == [3, 4, 5]
    obs = new[[*schemas.BC_STATE, *schemas.BC_WRENCH]].to_numpy()
    labels = np.array([skill.act(o).action for o in obs])
    np.testing.assert_allclose(new[list(schemas.BC_ACTION)].to_numpy(), labels, atol=1e-6)
    for start_id, run in new.groupby("start_id"):
        px = run["s_px"].to_numpy()  # believed, with the cell's state noise
        sign = 1.0 if start_id % 2 == 0 else -1.0
        assert sign * (px[-1] - px[0]) > 0.0003 * (len(px) - 1), (start_id, px)  # the slide
        assert np.ptp(run["s_pz"]) < 1.5e-3  # it never descends
    with pytest.raises(ValueError, match="no policies"):
        dagger_dataset(skill, [], base, states, cell, cfg, 7, "a", None)


def test_relabel_stage_refuses_another_datasets_policies(tmp_path):
    """The stage pairs the entry's base dataset with that dataset's own policies: a
    policy folder or a dataset file named otherwise is one clear error naming it, and
    nothing is written."""
    from peginhole.config import load_params
    from peginhole.stages.relabel_contact import run_relabel_contact

    from conftest import REPO

    params = load_params(REPO / "params.yaml")
    base = params.dagger_datasets["exp_6"].base
    out = tmp_path / "exp_6.parquet"
    for policies, data, wrong in ((tmp_path / "exp_6_naive", tmp_path / f"{base}.parquet",
                                   "exp_6_naive"),
                                  (tmp_path / base, tmp_path / "exp_6_naive.parquet",
                                   "exp_6_naive")):
        with pytest.raises(InputError, match=rf"name: expected .* {base!r}, found {wrong}$"):
            run_relabel_contact(params, "exp_6", tmp_path / "contact", policies, data, out)
    assert not out.exists()


def test_naive_twin_rows_carry_each_frame_wrench():
    n = 30
    t = np.arange(n) / 120.0
    poses = pd.DataFrame({"demo": "d0", "frame": np.arange(n), "time": t})
    p = np.column_stack([np.zeros(n), np.zeros(n), 0.01 - 0.0002 * np.arange(n)])
    for c, v in zip(schemas.PEG_POSE, [*p.T, *np.tile(UPRIGHT, (n, 1)).T], strict=True):
        poses[c] = v
    w = np.arange(n * 6, dtype=float).reshape(n, 6)
    for j, c in enumerate(schemas.WRENCH_H):
        poses[c] = w[:, j]
    per_frame = demo_wrench_dataset(poses, 1 / 60, PARAMS.control, full_step=False)
    full = demo_wrench_dataset(poses, 1 / 60, PARAMS.control)
    for df in (per_frame, full):
        assert list(df.columns) == list(schemas.BC_CONTACT_DATASET)
        np.testing.assert_array_equal(df[list(schemas.BC_WRENCH)].to_numpy(), w[df["step"]])
    assert per_frame["a_dpz"].iloc[0] == pytest.approx(-0.0004)  # two frames = one period
    assert full["a_dpz"].iloc[0] == pytest.approx(-0.001)  # five frames: a full step
    assert len(full) == n  # every frame, the last ones heading for the final pose
