"""The synthetic demonstrator: geometry respected, ends inserted, varied, seeded."""

from __future__ import annotations

import numpy as np
import pytest

from peginhole.config import Params
from peginhole.demos.demonstrator import _phase_profile, demonstrate
from peginhole.parts import penetration
from peginhole.seeding import rng_for
from peginhole.task_space import PegPoseParams, peg_pose, sample_task_space, tilt_of

from conftest import replace

PARAMS = Params()


def _demos(n: int, params: Params = PARAMS):
    out = []
    for i in range(n):
        rng = rng_for(1, "test-demos", i)
        start = sample_task_space(rng, 1, params.task_space)
        out.append((start, demonstrate(start, params.parts, params.demos, rng)))
    return out


@pytest.fixture(scope="module")
def demos():
    return _demos(20)


def test_peg_never_penetrates_the_hole_part(demos):
    for _, d in demos:
        assert penetration(d.R, d.p, PARAMS.parts).max() == 0.0


def test_penetration_check_detects_wall_and_bottom_violations():
    """The negative cases: the geometric check is not vacuous."""
    zero = np.zeros(3)
    def pose(offset, height, tilt):
        return peg_pose(PegPoseParams(zero + offset, zero, zero + height, zero + tilt, zero, zero))
    R, p = pose(0.001, -0.005, 0.0)  # 1 mm off-axis, 5 mm deep: through the wall
    assert penetration(R, p, PARAMS.parts).min() > 0.0007
    R, p = pose(0.0, -0.005, np.radians(5))  # rigidly tilted 5 degrees at 5 mm depth
    assert penetration(R, p, PARAMS.parts).min() > 0.0
    R, p = pose(0.0, -0.0125, 0.0)  # below the bottom of the bore
    assert penetration(R, p, PARAMS.parts).min() == pytest.approx(0.0005)
    R, p = pose(0.0001, -0.012, 0.0)  # inside the clearance, at the bottom: admissible
    assert penetration(R, p, PARAMS.parts).max() == 0.0


def test_demonstrations_start_at_the_start_state_and_end_inserted(demos):
    radial_clearance = 0.5 * PARAMS.parts.clearance_m
    for start, d in demos:
        R0, p0 = peg_pose(start)
        assert np.linalg.norm(d.p[0] - p0[0]) < 1e-3  # tremor only
        assert np.degrees(tilt_of(d.R[:1])[0] - tilt_of(R0)[0]) < 1.0
        end = slice(-10, None)
        assert np.all(np.abs(d.p[end, 2] + PARAMS.parts.depth_m) < 2e-4)
        assert np.all(np.hypot(d.p[end, 0], d.p[end, 1]) < radial_clearance)
        assert np.all(np.degrees(tilt_of(d.R[end])) < 0.2)


def test_demonstrations_approach_along_the_axis(demos):
    """Below the mouth the peg is centred and aligned (the paper's strategy)."""
    for _, d in demos:
        inside = d.p[:, 2] < 0
        assert inside.any()
        assert np.hypot(d.p[inside, 0], d.p[inside, 1]).max() < 0.5 * PARAMS.parts.clearance_m
        assert np.degrees(tilt_of(d.R[inside])).max() < 0.5


def test_speed_profiles_and_hesitations_differ(demos):
    durations = np.array([d.time[-1] for _, d in demos])
    assert durations.std() > 0.5
    rate = PARAMS.demos.rate_hz
    assert np.allclose(np.diff(demos[0][1].time), 1.0 / rate)
    # the fraction of the descent done at mid-time differs from demo to demo
    mid_progress = []
    for _, d in demos:
        descent = (d.p[0, 2] - d.p[:, 2]) / (d.p[0, 2] - d.p[-1, 2])
        mid_progress.append(np.interp(0.5 * d.time[-1], d.time, descent))
    assert np.std(mid_progress) > 0.05


def _interior_pause_s(params: Params, seed: int) -> float:
    """Time (s) the demonstrator's phase stands still between its first and last move."""
    _t, u = _phase_profile(rng_for(seed, "pause"), params.demos)
    du = np.diff(u)
    moving = np.flatnonzero(du > 1e-3 * np.median(du[du > 0]))
    core = du[moving[0] : moving[-1]]
    return float((core <= 1e-3 * np.median(du[du > 0])).sum() / params.demos.rate_hz)


def test_hesitations_stop_the_motion():
    pauses = [_interior_pause_s(PARAMS, s) for s in range(20)]
    none = replace(PARAMS, "demos", hesitations_max=0)
    assert sum(p >= PARAMS.demos.hesitation_min_s * 0.5 for p in pauses) >= 8
    assert max(_interior_pause_s(none, s) for s in range(20)) == 0.0


def test_demonstrations_are_seeded():
    a, b = _demos(2), _demos(2)
    for (_, da), (_, db) in zip(a, b, strict=True):
        np.testing.assert_array_equal(da.p, db.p)
        np.testing.assert_array_equal(da.R, db.R)
    assert not np.array_equal(a[0][1].p[:100], a[1][1].p[:100])
