"""The peg-in-hole environment: a Franka Panda inserting a peg, PyBullet + Gymnasium.

Observation
    The policy state of Eq. 12 (SPEC §2): the peg tip position in the hole frame H
    (m) and the peg orientation in H as a quaternion (x, y, z, w), ``w >= 0``;
    ``Box(-inf, inf, (7,), float32)``.
Action
    The increment of Eq. 13: ``(Δp, Δr)``, tip displacement (m) and rotation vector
    about the tip (rad) in H, ``R_next = Exp(Δr) R_now``; clipped to
    ``control.max_step_m`` and ``control.max_step_rad`` (the action space's bounds).
    Applied as position control: target tip pose = current tip pose + action, the
    tool-centre target (link 11) from it, IK, joint position control for
    ``sim.substeps`` physics steps, the joint targets interpolated from the current
    joints to the IK solution over the first three quarters of them.
Episode end
    terminated on success (tip within ``sim.success_tolerance_m`` of the mating
    depth), IK failure, leaving the workspace or a physics fault; truncated as a jam
    when the peg has been in contact for ``sim.jam_steps`` steps without getting
    0.1 mm deeper, or after ``sim.max_steps`` steps (a timeout, or a jam if the tip is
    inside the bore and stuck).
Reward
    1 on the step that succeeds, 0 otherwise.
Info
    ``depth`` (m below the mouth, negative above), ``lateral_error`` (m), ``tilt``
    (rad), ``peak_force`` (N, largest total normal contact force so far),
    ``max_penetration`` (m, deepest peg-hole contact penetration so far), ``success``
    and ``failure_reason`` (None or one of :data:`FAILURE_REASONS`).

The world frame is H: the hole block's top face is ``z = 0``. Gravity is off: the
Panda's own controller compensates it, and the peg's weight is negligible against
the contact forces of position control. The world is built once; every reset restores
its saved initial state (positions, velocities and contact points) before placing
the peg, so an episode depends only on its initial state, never on the episodes
before it (tested).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pybullet as pb
import pybullet_data
from scipy.spatial.transform import Rotation

from peginhole.config import ControlParams, PartsParams, SimParams, TaskSpaceParams
from peginhole.control.actions import apply_action, clip_action
from peginhole.maths import se3
from peginhole.sim.assets import write_assets
from peginhole.task_space import peg_pose, policy_state, sample_task_space, tilt_of

FAILURE_REASONS = ("timeout", "jam", "IK failure", "out of workspace", "physics fault")
ROBOT_BASE = (-0.5, 0.0, 0.0)
HOME = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785)
TOOL_LINK = 11
ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TORQUE_LIMITS = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
JAM_MIN_DEPTH_M = 0.001
JAM_WINDOW = 10
JAM_PROGRESS_M = 1e-4
CONSTRAINT_FORCE_N = 1e5
RAMP_FRACTION = 0.75
"""Share of a control step over which the joint targets are interpolated."""


def _as_params(cls: type, value: Any) -> Any:
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    return cls(**value)


class PegInHoleEnv(gym.Env):
    """Peg-in-hole insertion with a position-controlled Franka Panda (see module doc).

    Parameters
    ----------
    peg_diameter, clearance, depth : part geometry, m (clearance is diametral; zero or
        negative values build a zero-clearance or interference fit for validation).
    peg_length : length of the peg, m.
    sim : :class:`SimParams` or a dict of its fields.
    control : :class:`ControlParams` or a dict of its fields.
    task_space : :class:`TaskSpaceParams` for initial states drawn when ``reset`` gets
        no ``initial_state``.
    render_mode : None or ``"rgb_array"`` (headless tiny renderer).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, peg_diameter: float = 0.02, clearance: float = 0.0004,
                 depth: float = 0.012, peg_length: float = 0.06, sim: Any = None,
                 control: Any = None, task_space: Any = None,
                 render_mode: str | None = None):
        super().__init__()
        self.peg_radius = 0.5 * peg_diameter
        self.hole_radius = 0.5 * (peg_diameter + clearance)
        self.depth = depth
        self.peg_length = peg_length
        self.sim = _as_params(SimParams, sim)
        self.control = _as_params(ControlParams, control)
        self.task_space = _as_params(TaskSpaceParams, task_space)
        self.parts = PartsParams(peg_diameter_m=peg_diameter, clearance_m=max(clearance, 1e-9),
                                 depth_m=depth, peg_length_m=peg_length)
        self.render_mode = render_mode
        limits = np.array([self.control.max_step_m] * 3 + [self.control.max_step_rad] * 3,
                          dtype=np.float32)
        self.action_space = gym.spaces.Box(-limits, limits, dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (7,), dtype=np.float32)
        self._assets = tempfile.TemporaryDirectory(prefix="peginhole-")
        self._hole_urdf, self._peg_urdf = write_assets(
            Path(self._assets.name), self.hole_radius, depth, self.peg_radius, peg_length)
        self._client = pb.connect(pb.DIRECT)
        self._world: int | None = None
        self._constraint = -1
        self._steps = 0
        self._peak_force = 0.0
        self._max_penetration = 0.0
        self._history: list[float] = []
        self._deepest, self._stalled = 0.0, 0

    # ---- world ----

    def _build_world(self) -> None:
        c = self._client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, 0.0, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.sim.time_step_s, numSolverIterations=self.sim.solver_iterations,
            contactBreakingThreshold=self.sim.contact_breaking_threshold_m,
            contactERP=self.sim.contact_erp, physicsClientId=c)
        self._hole = pb.loadURDF(str(self._hole_urdf), useFixedBase=True, physicsClientId=c)
        self._peg = pb.loadURDF(str(self._peg_urdf), basePosition=[0.0, 0.0, 0.3],
                                flags=pb.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=c)
        for body in (self._hole, self._peg):
            pb.changeDynamics(body, -1, collisionMargin=self.sim.collision_margin_m,
                              lateralFriction=self.sim.friction, physicsClientId=c)
        self._robot = pb.loadURDF(f"{pybullet_data.getDataPath()}/franka_panda/panda.urdf",
                                  basePosition=ROBOT_BASE, useFixedBase=True, physicsClientId=c)
        for link in range(-1, pb.getNumJoints(self._robot, physicsClientId=c)):
            pb.setCollisionFilterPair(self._robot, self._peg, link, -1, 0, physicsClientId=c)

    def _tool_target(self, R: np.ndarray, p: np.ndarray) -> tuple[list[float], list[float]]:
        """Tool-centre pose (position, xyzw quaternion) holding the tip at ``(R, p)``."""
        tool = p - R[:, 2] * self.sim.grasp_offset_m
        return tool.tolist(), Rotation.from_matrix(R).as_quat().tolist()

    def _ik(self, R: np.ndarray, p: np.ndarray) -> np.ndarray:
        pos, quat = self._tool_target(R, p)
        q = pb.calculateInverseKinematics(
            self._robot, TOOL_LINK, pos, quat, maxNumIterations=self.sim.ik_iterations,
            residualThreshold=self.sim.ik_residual, physicsClientId=self._client)
        return np.asarray(q[:7])

    def _place(self, R: np.ndarray, p: np.ndarray) -> None:
        """Teleport the arm so that the peg tip sits at ``(R, p)``; attach the peg."""
        c = self._client
        for j, q in zip(ARM_JOINTS, HOME, strict=True):
            pb.resetJointState(self._robot, j, q, physicsClientId=c)
        for j in FINGER_JOINTS:
            pb.resetJointState(self._robot, j, 0.01, physicsClientId=c)
        for _ in range(5):  # IK seeded from the last solution converges to microns
            for j, q in zip(ARM_JOINTS, self._ik(R, p), strict=True):
                pb.resetJointState(self._robot, j, q, physicsClientId=c)
        tool = pb.getLinkState(self._robot, TOOL_LINK, computeForwardKinematics=True,
                               physicsClientId=c)
        R_tool = Rotation.from_quat(tool[5]).as_matrix()
        tip = np.asarray(tool[4]) + R_tool[:, 2] * self.sim.grasp_offset_m
        pb.resetBasePositionAndOrientation(self._peg, tip.tolist(), tool[5], physicsClientId=c)
        cid = pb.createConstraint(self._robot, TOOL_LINK, self._peg, -1, pb.JOINT_FIXED,
                                  [0, 0, 0], [0, 0, self.sim.grasp_offset_m], [0, 0, 0],
                                  physicsClientId=c)
        pb.changeConstraint(cid, maxForce=CONSTRAINT_FORCE_N, physicsClientId=c)
        self._constraint = cid
        self._command(self._joints())

    def _joints(self) -> np.ndarray:
        return np.array([s[0] for s in pb.getJointStates(self._robot, list(ARM_JOINTS),
                                                          physicsClientId=self._client)])

    def _command(self, q: np.ndarray) -> None:
        pb.setJointMotorControlArray(
            self._robot, list(ARM_JOINTS), pb.POSITION_CONTROL, targetPositions=q.tolist(),
            positionGains=[self.sim.position_gain] * 7,
            forces=[f * self.sim.torque_scale for f in TORQUE_LIMITS],
            physicsClientId=self._client)

    def peg_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Current peg pose in H: rotation ``(3, 3)`` and tip ``(3,)`` in m."""
        pos, quat = pb.getBasePositionAndOrientation(self._peg, physicsClientId=self._client)
        return Rotation.from_quat(quat).as_matrix(), np.asarray(pos)

    def contact(self) -> tuple[float, float]:
        """Total normal force (N) and deepest penetration (m, >= 0) of peg-hole contacts."""
        points = pb.getContactPoints(self._peg, self._hole, physicsClientId=self._client)
        if not points:
            return 0.0, 0.0
        return float(sum(pt[9] for pt in points)), float(max(0.0, -min(pt[8] for pt in points)))

    # ---- gymnasium API ----

    def _observation(self) -> np.ndarray:
        R, p = self.peg_pose()
        return policy_state(R[None], p[None])[0].astype(np.float32)

    def _info(self, failure: str | None = None) -> dict[str, Any]:
        R, p = self.peg_pose()
        depth = float(-p[2])
        return {"depth": depth, "lateral_error": float(np.hypot(p[0], p[1])),
                "tilt": float(tilt_of(R[None])[0]), "peak_force": self._peak_force,
                "max_penetration": self._max_penetration,
                "success": bool(depth >= self.depth - self.sim.success_tolerance_m),
                "failure_reason": failure}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        state = (options or {}).get("initial_state")
        if state is None:
            R, p = peg_pose(sample_task_space(self.np_random, 1, self.task_space))
            R, p = R[0], p[0]
        else:
            state = np.asarray(state, dtype=float)
            if state.shape != (7,) or not np.all(np.isfinite(state)):
                raise ValueError(f"options['initial_state']: expected 7 finite numbers "
                                 f"(tip x, y, z in m, quaternion x, y, z, w), found {state!r}")
            R, p = se3.quat_to_matrix(state[None, 3:])[0], state[:3]
        if self._world is None:
            self._build_world()
            self._world = pb.saveState(physicsClientId=self._client)
        else:
            pb.removeConstraint(self._constraint, physicsClientId=self._client)
            pb.restoreState(self._world, physicsClientId=self._client)
        self._place(R, p)
        self._steps = 0
        self._peak_force = 0.0
        self._max_penetration = 0.0
        self._history = [float(p[2])]
        self._deepest, self._stalled = float(p[2]), 0
        return self._observation(), self._info()

    def step(self, action):
        a = clip_action(np.asarray(action, dtype=float).reshape(1, 6), self.control)
        R, p = self.peg_pose()
        R_t, p_t = apply_action(R[None], p[None], a)
        q_target = self._ik(R_t[0], p_t[0])
        q_start = self._joints()
        ramp = max(1, round(RAMP_FRACTION * self.sim.substeps))
        penetration, fault = 0.0, False
        for k in range(self.sim.substeps):
            # joint targets move along the joint-space segment: for a millimetre step it is
            # a straight tip path; one jump to the final target swings the tip sideways by
            # about half a millimetre mid-step
            self._command(q_start + min(1.0, (k + 1) / ramp) * (q_target - q_start))
            pb.stepSimulation(physicsClientId=self._client)
            force, pen = self.contact()
            self._peak_force = max(self._peak_force, force)
            penetration = max(penetration, pen)
        self._steps += 1
        self._max_penetration = max(self._max_penetration, penetration)
        R1, p1 = self.peg_pose()
        self._history.append(float(p1[2]))
        if p1[2] < self._deepest - JAM_PROGRESS_M:
            self._deepest, self._stalled = float(p1[2]), 0
        elif force > 0.0:
            self._stalled += 1
        fault = not (np.all(np.isfinite(p1)) and np.all(np.isfinite(R1))) or (
            penetration > self.sim.fault_penetration_m)
        info = self._info()
        failure = None
        if fault:
            failure = "physics fault"
        elif info["success"]:
            pass
        elif (np.hypot(p1[0], p1[1]) > self.sim.workspace_lateral_m
              or p1[2] > self.sim.workspace_height_m):
            failure = "out of workspace"
        elif penetration == 0.0 and (np.linalg.norm(p1 - p_t[0]) > self.sim.ik_error_m):
            failure = "IK failure"
        terminated = info["success"] or failure is not None
        jammed = not terminated and self._stalled >= self.sim.jam_steps
        truncated = not terminated and (jammed or self._steps >= self.sim.max_steps)
        if jammed:
            failure = "jam"
        elif truncated:
            recent = self._history[-JAM_WINDOW:]
            stuck = max(recent) - min(recent) < JAM_PROGRESS_M
            failure = "jam" if (info["depth"] > JAM_MIN_DEPTH_M and stuck) else "timeout"
        info["failure_reason"] = failure
        return self._observation(), float(info["success"]), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        view = pb.computeViewMatrix([0.12, -0.12, 0.1], [0.0, 0.0, 0.0], [0, 0, 1])
        proj = pb.computeProjectionMatrixFOV(50, 320 / 240, 0.01, 2.0)
        _, _, rgb, _, _ = pb.getCameraImage(320, 240, view, proj, renderer=pb.ER_TINY_RENDERER,
                                            physicsClientId=self._client)
        return np.asarray(rgb, dtype=np.uint8).reshape(240, 320, 4)[:, :, :3]

    def close(self):
        if self._client is not None and pb.isConnected(self._client):
            pb.disconnect(self._client)
        self._client = None
        self._assets.cleanup()
