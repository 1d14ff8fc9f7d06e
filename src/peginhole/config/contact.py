"""Sections of the contact skill (EXP_6): its thresholds and gait, and its physics datasets.

docs/method.md § "The contact skill" describes the model these parameterise. The
contact stage's model (where the hole is, given the wrench) is fitted from the contact
demonstrations; the numbers here are how a Panda under impedance control executes it
(a hop on the face, a compliant descent in the bore), chosen on the validation states
(docs/evaluation.md § "What was chosen on which states").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from peginhole.config.loader import Section, count, non_negative, param, positive, within


@dataclass(frozen=True)
class ContactSkillParams(Section):
    """The contact skill's stage switches and its execution on the arm (SI units).

    ``onset_m``: a demonstration's approach starts where its tip has moved this far
    (the hold before it is left out of the approach's ProMP). Stages, from one
    observation (pose in Ĥ and the wrist sensor's wrench): **bore**
    when the tip is more than ``drop_m`` below the believed face; else **face** when the
    normal force ``Fz`` exceeds ``contact_force_n``; else **touch** below
    ``search_height_m`` (come down ``hop_descent_m``: the landing is the tap); else
    **approach** (the ProMP of the demonstrations' approaches, its descent slowed to
    ``descent_gain`` of the height above the face, at least ``touch_step_m``).
    In the bore's first ``mouth_depth_m``, a rim resting on the face (pressed by more
    than ``contact_force_n``, the force nearer vertical than horizontal, the centre of
    pressure beyond ``mouth_lever_fraction`` of the peg radius from the peg's axis)
    moves the tip ``mouth_step_m`` away from it, towards the hole's axis (0: off; so
    does a ``mouth_depth_m`` at most ``drop_m``).
    """

    onset_m: float = param(0.001, positive, "a length > 0 m", unit="m")
    contact_force_n: float = param(0.5, positive, "a force > 0 N", unit="N")
    drop_m: float = param(0.00025, positive, "a depth > 0 m", unit="m")
    search_height_m: float = param(0.0002, positive, "a height > 0 m", unit="m")
    descent_gain: float = param(0.3, within(0, 1), "a fraction of the height in [0, 1]")
    touch_step_m: float = param(0.0001, positive, "a step > 0 m", unit="m")
    hop_descent_m: float = param(0.0003, positive, "a step > 0 m", unit="m")
    hop_step_m: float = param(0.0003, positive, "a step > 0 m", unit="m")
    min_lever_m: float = param(0.002, non_negative, "a length >= 0 m", unit="m")
    press_n: float = param(1.5, positive, "a force > 0 N", unit="N")
    press_gain_m_per_n: float = param(2e-5, positive, "a compliance > 0 m/N", unit="m/N")
    press_step_m: float = param(0.0002, positive, "a step > 0 m", unit="m")
    face_align_gain: float = param(1.0, within(0, 1), "a fraction in [0, 1]")
    bore_step_m: float = param(0.0003, positive, "a step > 0 m", unit="m")
    bore_slow_step_m: float = param(0.0002, positive, "a step > 0 m", unit="m")
    bore_slow_zone_m: float = param(0.001, non_negative, "a length >= 0 m", unit="m")
    stop_short_m: float = param(0.00025, non_negative, "a length >= 0 m", unit="m")
    bore_force_n: float = param(15.0, positive, "a force > 0 N", unit="N")
    lateral_admittance_m_per_n: float = param(2e-5, non_negative, "a compliance >= 0 m/N",
                                              unit="m/N")
    lateral_max_m: float = param(0.0002, non_negative, "a step >= 0 m", unit="m")
    rot_admittance_rad_per_nm: float = param(0.2, non_negative,
                                             "a compliance >= 0 rad/(N·m)", unit="rad/(N·m)")
    mouth_depth_m: float = param(0.003, non_negative, "a depth >= 0 m", unit="m")
    mouth_lever_fraction: float = param(0.7, within(0, 1), "a fraction of the peg radius "
                                        "in [0, 1]")
    mouth_step_m: float = param(0.0001, non_negative, "a step >= 0 m", unit="m")


@dataclass(frozen=True)
class ContactAugmentParams(Section):
    """Physics datasets of the contact skill: roll-outs in the cell under sampled errors.

    ``n_starts`` training-stream start states, each rolled out once with the contact
    skill under impedance control, with errors of the cell drawn per roll-out
    (uniform magnitudes up to these maxima, directions the episode's own), and the
    executed action perturbed by Gaussian noise (DART: ``noise_pos_m`` per axis,
    ``noise_rot_rad`` per rotation-vector component) while every visited state is
    labelled with the skill's clean action.
    """

    n_starts: int = param(1200, count(1), "an integer >= 1")
    hole_lateral_max_m: float = param(0.002, within(0, 0.01), "a length in [0, 0.01] m",
                                      unit="m")
    hole_tilt_max_rad: float = param(math.radians(3.0), within(0, 0.2),
                                     "an angle in [0, 0.2] rad", unit="rad")
    state_bias_max_m: float = param(0.0002, within(0, 0.01), "a length in [0, 0.01] m",
                                    unit="m")
    state_noise_max_m: float = param(0.0002, within(0, 0.01), "a std in [0, 0.01] m",
                                     unit="m")
    noise_pos_m: float = param(0.00015, non_negative, "a standard deviation >= 0 m", unit="m")
    noise_rot_rad: float = param(math.radians(0.1), non_negative,
                                 "a standard deviation >= 0 rad", unit="rad")
