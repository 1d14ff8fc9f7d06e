"""The contact skill on the validation states: how its gait was chosen, rerunnable.

Runs the contact skill of ``--models`` (default ``models/contact``, from ``dvc repro
contact_models``) alone, under impedance control, on ``--states`` validation states
(never evaluation states) for each error level and each variant of the gait, and prints
the success rate, the failures, the median steps of the successes and the p95 of their
filtered peak force. A variant is a dict of ``contact_skill`` fields.

Usage::

    python benchmarks/contact_skill.py                      # the defaults, the usual levels
    python benchmarks/contact_skill.py --variants '[{}, {"bore_step_m": 0.001}]'
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import time

import numpy as np

from peginhole.config import ObsMode, load_params
from peginhole.control.contact_controller import ContactController
from peginhole.evaluation.executors import open_executor
from peginhole.evaluation.runner import evaluate
from peginhole.evaluation.states import draw_states, episode_base_seed
from peginhole.skill.contact import CONTACT_READING, load_contact_skill

LEVELS = ('[{}, {"errors.hole_lateral_m": 0.001}, {"errors.hole_tilt_rad": 0.0349},'
          ' {"errors.hole_lateral_m": 0.0015}, {"errors.hole_lateral_m": 0.002},'
          ' {"errors.hole_uniform_m": 0.001},'
          ' {"errors.state_bias_pos_m": 0.0002, "errors.state_noise_pos_m": 0.0002}]')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", default="models/contact")
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--states", type=int, default=60)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--levels", default=LEVELS, help="a list of cell changes")
    parser.add_argument("--variants", default="[{}]", help="a list of contact_skill changes")
    args = parser.parse_args()
    params = load_params(args.params)
    states = draw_states(params.base.seed, "validation", args.states, params.task_space)
    skill = load_contact_skill(args.models, params.method_for(CONTACT_READING),
                               params.contact_skill, params.control)
    print(f"contact skill of {args.models}, {args.states} validation states a point, "
          "impedance control")
    with open_executor("process", args.workers) as pool:
        for variant in ast.literal_eval(args.variants):
            s = dataclasses.replace(skill, cfg=dataclasses.replace(params.contact_skill,
                                                                   **variant))
            for change in ast.literal_eval(args.levels):
                cell = dataclasses.replace(params.cell("impedance", change),
                                           obs_mode=ObsMode.POSE_WRENCH)
                start = time.perf_counter()
                ep, _ = evaluate(ContactController(s), states, cell, pool,
                                 episode_base_seed(params.base.seed, "validation"),
                                 progress=False)
                ok = ep[ep["success"]]
                p95 = (f"{np.percentile(ok['peak_filtered_force_n'], 95):.1f} N"
                       if len(ok) else "-")
                steps = f"{ok['steps'].median():.0f}" if len(ok) else "-"
                print(f"{variant or 'defaults'} {change or 'nominal'}: "
                      f"{100 * ep['success'].mean():.1f}% "
                      f"{ep['failure_reason'].value_counts().to_dict()} steps {steps}, "
                      f"filtered peak p95 {p95} ({time.perf_counter() - start:.0f} s)",
                      flush=True)


if __name__ == "__main__":
    main()
