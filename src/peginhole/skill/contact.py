"""The contact skill (EXP_6): the paper's ProMP for the approach, a model of touch for the rest.

docs/method.md § "The contact skill" gives the design and the alternatives measured.
In short, a demonstration of a person finding the hole by feel has four stages, told
apart by the pose and the wrench alone (:func:`contact_stages`): the **approach** in
free space, the **touch** just above the face, the **face** (pressed on the block's
top face, searching) and the **bore** (the tip below the face, inserting).

* The approach is the paper's method unchanged: a ProMP with time stages over the
  geometric features of the demonstrations' approaches (each from its start to its
  first contact), and its knowledge action.
* The face stage has a model of its own, fitted from the demonstrations' face frames,
  where the capture knows both what the peg felt and where the hole really was: a
  joint Gaussian over ``(u, o)``, ``u (2,)`` the unit direction of the centre of
  pressure in the face plane (from the tip wrench, :func:`pressure_direction`) and
  ``o (2,)`` the hole axis relative to the tip (m). Conditioning it on a felt ``u``,
  as the ProMP is conditioned on a via-point, gives where the hole is expected:
  ``E[o | u] = μ_o + Σ_ou Σ_uu⁻¹ (u − μ_u)`` (:meth:`ContactModel.hole_offset`).
* The knowledge action of the face stage steps towards that expectation, hopping
  (the arm cannot slide a peg pressed on a face of friction 0.9); in the bore it
  descends compliantly. How the arm executes the steps (hop length, press, admittance)
  is the arm's, not the person's: :class:`~peginhole.config.contact.ContactSkillParams`.

Frames and units: poses in the (believed) hole frame, m and rad; forces on the peg in
N, torques about the tip in N·m, in the same frame.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from peginhole.actions import clip_action
from peginhole.config import ControlParams, MethodParams
from peginhole.config.contact import ContactSkillParams
from peginhole.errors import InputError
from peginhole.maths import se3
from peginhole.skill.knowledge import knowledge_action
from peginhole.skill.model import SkillModel

FORMAT_VERSION = 1
CONTACT_READING = "default"
"""The reading of the approach's knowledge action (the project's)."""
APPROACH, TOUCH, FACE, BORE = 0, 1, 2, 3
STAGE_NAMES = ("approach", "touch", "face", "bore")
MIN_FACE_FRAMES = 20
"""Fewer face frames than this cannot fit a 4-D Gaussian with any confidence."""


def pressure_direction(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Unit direction ``(B, 2)`` of the centre of pressure in the face plane.

    For a peg pressed on the face, the contact force ``force (B, 3)`` (N, on the peg,
    ``Fz > 0``) acts at ``c = (−τy / Fz, τx / Fz)`` relative to the tip, from the torque
    about the tip ``torque (B, 3)`` (N·m): ``τ = c × F`` with the force along z. Rows
    with ``Fz <= 0`` or ``c = 0`` give ``(0, 0)``.
    """
    force, torque = np.atleast_2d(force), np.atleast_2d(torque)
    fz = force[:, 2]
    ok = fz > 0.0
    c = np.zeros((len(fz), 2))
    c[ok, 0] = -torque[ok, 1] / fz[ok]
    c[ok, 1] = torque[ok, 0] / fz[ok]
    n = np.linalg.norm(c, axis=1)
    out = np.zeros_like(c)
    nz = n > 0.0
    out[nz] = c[nz] / n[nz, None]
    return out


def contact_stages(p: np.ndarray, wrench: np.ndarray, cfg: ContactSkillParams) -> np.ndarray:
    """Stage ``(F,)`` (:data:`APPROACH` … :data:`BORE`) of tip positions ``p (F, 3)`` (m,
    in the hole frame) with wrenches ``wrench (F, 6)`` (N, N·m); the rule of
    :class:`~peginhole.config.contact.ContactSkillParams`."""
    p, wrench = np.atleast_2d(p), np.atleast_2d(wrench)
    stage = np.where(p[:, 2] > cfg.search_height_m, APPROACH, TOUCH)
    stage = np.where(wrench[:, 2] > cfg.contact_force_n, FACE, stage)
    return np.where(p[:, 2] < -cfg.drop_m, BORE, stage)


@dataclass(frozen=True)
class ContactModel:
    """The face stage's model: a joint Gaussian over ``(u_x, u_y, o_x, o_y)``.

    mean : (4,) ``μ = (μ_u, μ_o)``; u unitless, o in m.  cov : (4, 4).
    n_frames, n_demos : the face frames and demonstrations it was fitted on.
    peg_radius_m : the demonstrations' peg radius (where the rim is), m.
    """

    mean: np.ndarray
    cov: np.ndarray
    n_frames: int
    n_demos: int
    peg_radius_m: float

    @property
    def gain(self) -> np.ndarray:
        """``Σ_ou Σ_uu⁻¹`` (2, 2), m: how the expected hole moves with the felt direction."""
        return self.cov[2:, :2] @ np.linalg.inv(self.cov[:2, :2])

    def hole_offset(self, u: np.ndarray) -> np.ndarray:
        """Expected hole axis relative to the tip ``(B, 2)`` (m) given directions ``u (B, 2)``."""
        u = np.atleast_2d(u)
        return self.mean[2:] + (u - self.mean[:2]) @ self.gain.T

    def offset_cov(self) -> np.ndarray:
        """Covariance ``(2, 2)`` (m²) of the hole given ``u`` (the same for every ``u``)."""
        return self.cov[2:, 2:] - self.gain @ self.cov[:2, 2:]

    def save(self, path: Path) -> None:
        """Write the model as JSON (numbers in SI units)."""
        doc = {"format_version": FORMAT_VERSION, "variables": ["u_x", "u_y", "o_x_m", "o_y_m"],
               "mean": self.mean.tolist(), "cov": self.cov.tolist(),
               "gain_m": self.gain.tolist(), "n_frames": self.n_frames,
               "n_demos": self.n_demos, "peg_radius_m": self.peg_radius_m}
        Path(path).write_text(json.dumps(doc, indent=2) + "\n")

    @classmethod
    def load(cls, path: Path) -> ContactModel:
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except FileNotFoundError:
            raise InputError(path, "file", "a contact model (run the contact_models stage)",
                             "no such file") from None
        if doc.get("format_version") != FORMAT_VERSION:
            raise InputError(path, "format_version", str(FORMAT_VERSION),
                             repr(doc.get("format_version")))
        return cls(np.asarray(doc["mean"], float), np.asarray(doc["cov"], float),
                   int(doc["n_frames"]), int(doc["n_demos"]), float(doc["peg_radius_m"]))


def fit_contact_model(demos: list[tuple[np.ndarray, np.ndarray]], cfg: ContactSkillParams,
                      peg_radius_m: float, source: str | Path = "demonstrations"
                      ) -> ContactModel:
    """Fit the face stage's Gaussian to the face frames of ``demos``.

    ``demos``: per demonstration the true tip positions ``p (F, 3)`` in the hole frame
    (m) and the tip wrench ``(F, 6)`` in the same frame (N, N·m). A face frame is one of
    stage :data:`FACE` with ``Fz > 0``; its ``o`` is ``−p[:2]``.

    Raises
    ------
    InputError
        Naming ``source``: fewer than :data:`MIN_FACE_FRAMES` face frames (the
        demonstrations never searched on the face), or directions that do not vary.
    """
    dirs, offsets, used = [], [], 0
    for p, wrench in demos:
        face = (contact_stages(p, wrench, cfg) == FACE) & (wrench[:, 2] > 0.0)
        if face.any():
            used += 1
            dirs.append(pressure_direction(wrench[face, :3], wrench[face, 3:]))
            offsets.append(-p[face, :2])
    n = sum(len(u) for u in dirs)
    if n < MIN_FACE_FRAMES:
        raise InputError(source, "face frames", f"at least {MIN_FACE_FRAMES} frames pressed "
                         f"on the face (force above {cfg.contact_force_n} N, tip above "
                         f"-{cfg.drop_m} m)", str(n))
    X = np.hstack([np.concatenate(dirs), np.concatenate(offsets)])
    cov = np.cov(X.T)
    if np.linalg.cond(cov[:2, :2]) > 1e8:
        raise InputError(source, "face frames", "centre-of-pressure directions that vary",
                         "one direction")
    return ContactModel(X.mean(axis=0), cov, n, used, float(peg_radius_m))


class ContactAction(NamedTuple):
    """The knowledge action of one observation: ``action (6,)`` clipped, ``stage``."""

    action: np.ndarray
    stage: int


@dataclass(frozen=True)
class ContactSkill:
    """The contact skill: the approach ProMP, the face model and the arm's gait.

    ``approach`` is the :class:`SkillModel` of the approaches (its ``depth`` the mating
    depth), ``face`` the :class:`ContactModel`, ``method`` the reading of the
    approach's knowledge action, ``cfg`` the stage switches and the gait, ``control``
    the step limits.
    """

    approach: SkillModel
    face: ContactModel
    method: MethodParams
    cfg: ContactSkillParams
    control: ControlParams

    def act(self, obs: np.ndarray) -> ContactAction:
        """Knowledge action for one ``pose_wrench`` observation ``(13,)`` (pose in Ĥ, the
        wrist sensor's force N and torque about the believed tip N·m, in Ĥ)."""
        obs = np.asarray(obs, dtype=float)
        if obs.shape[0] < 13:
            raise ValueError(f"the contact skill needs the pose_wrench observation (13 "
                             f"numbers), found {obs.shape[0]}")
        p, q, force, torque = obs[:3], obs[3:7], obs[7:10], obs[10:13]
        R = se3.quat_to_matrix(q[None] / np.linalg.norm(q))[0]
        stage = int(contact_stages(p[None], obs[None, 7:13], self.cfg)[0])
        c = self.cfg
        if stage == APPROACH:
            a = knowledge_action(self.approach, R[None], p[None].copy(), self.method,
                                 self.control).action[0]
            # slow down towards the face: the peg's lowest point is r sin(tilt) under the tip
            height = float(p[2]) - self.face.peg_radius_m * math.sqrt(
                max(0.0, 1.0 - R[2, 2] ** 2))
            a[2] = max(a[2], -max(c.touch_step_m, c.descent_gain * height))
        elif stage == TOUCH:
            a = np.array([0.0, 0.0, -c.hop_descent_m, 0.0, 0.0, 0.0])
        elif stage == FACE:
            a = self._face(R, force, torque)
        else:
            a = self._bore(p, force, torque)
        return ContactAction(clip_action(a[None], self.control)[0], stage)

    def _face(self, R: np.ndarray, force: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """A hop towards the expected hole: a lateral step of at most ``hop_step_m`` when
        the centre of pressure is more than ``min_lever_m`` off the axis, the height
        regulated to press with ``press_n`` (a lift after a harder landing); no rotation
        (under impedance a zero rotation increment leaves the peg free to square itself
        on the face)."""
        c = self.cfg
        lever = float(np.hypot(torque[0], torque[1])) / force[2]  # |centre of pressure|
        dxy = np.zeros(2)
        if lever > c.min_lever_m:  # near the axis the direction says little
            u = pressure_direction(force, torque)
            dxy = _clip_norm(self.face.hole_offset(u)[0], c.hop_step_m)
        dz = float(np.clip(c.press_gain_m_per_n * (force[2] - c.press_n), -c.press_step_m,
                           c.press_step_m))
        dr = c.face_align_gain * upright_rotvec(R) if c.face_align_gain else np.zeros(3)
        return np.array([dxy[0], dxy[1], dz, *dr])

    def _bore(self, p: np.ndarray, force: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """Descend to ``stop_short_m`` above the mating depth, slowing within
        ``bore_slow_zone_m`` of it and as the contact force nears ``bore_force_n`` (where
        the descent stops), moving with the lateral force and turning with the torque
        about the tip. Just inside the mouth (tip less than ``mouth_depth_m`` deep), a
        normal force above ``contact_force_n`` that is nearer vertical than horizontal
        (the face's, not a wall's) with its centre of pressure near the rim says the rim
        rests on the face beside the mouth (yielding to its torque alone tilts the peg
        into a jam): the tip also steps ``mouth_step_m`` away from that centre, towards
        the hole's axis, on top of the admittance's step."""
        c = self.cfg
        to_go = float(p[2]) - (c.stop_short_m - self.approach.depth)
        step = c.bore_slow_step_m if to_go < c.bore_slow_zone_m else c.bore_step_m
        ease = max(0.0, 1.0 - float(np.linalg.norm(force)) / c.bore_force_n)
        dz = -max(0.0, min(step * ease, to_go))
        dxy = _clip_norm(c.lateral_admittance_m_per_n * force[:2], c.lateral_max_m)
        if (c.mouth_step_m and -float(p[2]) < c.mouth_depth_m
                and force[2] > c.contact_force_n
                and float(np.hypot(force[0], force[1])) < force[2]):
            # pressed (more than the contact threshold), and by the face rather than a
            # wall of the bore (the force nearer the face's normal than a wall's)
            lever = float(np.hypot(torque[0], torque[1])) / force[2]
            if lever > c.mouth_lever_fraction * self.face.peg_radius_m:
                # the peg is in the mouth with its rim on the face: the hole is the other way
                dxy = dxy - c.mouth_step_m * pressure_direction(force, torque)[0]
        dr = c.rot_admittance_rad_per_nm * np.array([torque[0], torque[1], 0.0])
        return np.array([dxy[0], dxy[1], dz, *dr])


def upright_rotvec(R: np.ndarray) -> np.ndarray:
    """The smallest rotation vector ``(3,)`` (rad) turning the peg axis ``R[:, 2]`` onto
    the believed hole axis ``-z``."""
    a = R[:, 2]
    cross = np.cross(a, [0.0, 0.0, -1.0])
    s = float(np.linalg.norm(cross))
    if s < 1e-12:
        return np.zeros(3)
    return cross * (math.atan2(s, -float(a[2])) / s)


def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


def load_contact_skill(folder: Path, method: MethodParams, cfg: ContactSkillParams,
                       control: ControlParams) -> ContactSkill:
    """The skill of a ``contact_models`` folder: ``approach.npz/json`` and ``face.json``."""
    folder = Path(folder)
    return ContactSkill(SkillModel.load(folder / "approach"),
                        ContactModel.load(folder / "face.json"), method, cfg, control)


__all__ = ["APPROACH", "BORE", "CONTACT_READING", "FACE", "STAGE_NAMES", "TOUCH", "ContactModel",
           "ContactSkill", "contact_stages", "fit_contact_model", "load_contact_skill",
           "pressure_direction"]
