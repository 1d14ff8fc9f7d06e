"""The skill model of one representation: ProMP, time stages and stage Gaussians.

Everything is fitted in standardised feature units (the model's own ``center`` and
``scale``); artefacts stay in SI units. Saved as ``<name>.npz`` (arrays) plus
``<name>.json`` (metadata, format version): no pickled classes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from peginhole.config import MethodParams, ModelsParams
from peginhole.errors import InputError
from peginhole.maths.promp import ProMP
from peginhole.maths.time_stages import StageGaussians, fit_stage_gaussians, segment
from peginhole.skill.alignment import AlignedSet
from peginhole.skill.representations import Cartesian, Geometric, representation

FORMAT_VERSION = 2
MIN_STAGE_FLOOR = 1e-6
"""Stage std floor used when ``stage_cov_floor`` is 0, to keep covariances invertible."""


@dataclass(frozen=True)
class SkillModel:
    """A fitted skill model.

    representation : ``"geometric"`` or ``"cartesian"``.
    columns : the D modelled features.
    center, scale : (D,) standardisation, SI units.
    phase : (T,) phase grid of the aligned set.
    mean_traj : (T, D) standardised mean of the aligned demonstrations.
    promp : ProMP over the D standardised features.
    bounds : (K, 2) inclusive stage bounds on the phase grid.
    stages : Gaussians of the stages over the likelihood dimensions.
    likelihood_dims, condition_dims : (D,) bool.
    obs_var : via-point observation variance (standardised units).
    depth : mating depth of the parts the demonstrations were recorded with, m.
    encoding : rotation encoding of the Cartesian features (None for geometric).
    """

    representation: str
    columns: tuple[str, ...]
    center: np.ndarray
    scale: np.ndarray
    phase: np.ndarray
    mean_traj: np.ndarray
    promp: ProMP
    bounds: np.ndarray
    stages: StageGaussians
    likelihood_dims: np.ndarray
    condition_dims: np.ndarray
    obs_var: float
    depth: float
    encoding: str | None = None

    @property
    def rep(self) -> Geometric | Cartesian:
        return representation(self.representation, self.encoding)

    @property
    def n_stages(self) -> int:
        return len(self.bounds)

    def standardise(self, Y: np.ndarray) -> np.ndarray:
        return (Y - self.center) / self.scale

    def unstandardise(self, Z: np.ndarray) -> np.ndarray:
        return Z * self.scale + self.center

    def stage_phase(self, k: np.ndarray, where: str = "midpoint") -> np.ndarray:
        """Phase of stage ``k (B,)``: its midpoint or its start."""
        start = self.phase[self.bounds[k, 0]]
        if where == "start":
            return start
        return 0.5 * (start + self.phase[self.bounds[k, 1]])

    # ---- persistence ----

    def save(self, stem: Path) -> None:
        """Write ``stem.npz`` and ``stem.json``."""
        stem = Path(stem)
        np.savez(stem.with_suffix(".npz"), center=self.center, scale=self.scale,
                 phase=self.phase, mean_traj=self.mean_traj, mean_w=self.promp.mean_w,
                 cov_w=self.promp.cov_w, noise_var=self.promp.noise_var, bounds=self.bounds,
                 stage_mean=self.stages.mean, stage_cov=self.stages.cov,
                 likelihood_dims=self.likelihood_dims, condition_dims=self.condition_dims)
        meta = {"format_version": FORMAT_VERSION, "representation": self.representation,
                "columns": list(self.columns), "n_basis": self.promp.n_basis,
                "basis_overlap": self.promp.overlap, "joint": self.promp.joint,
                "obs_var": self.obs_var, "depth_m": self.depth, "n_stages": self.n_stages,
                "rotation_encoding": self.encoding,
                "stage_phases": [[float(self.phase[a]), float(self.phase[b])]
                                 for a, b in self.bounds]}
        stem.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")

    @classmethod
    def load(cls, stem: Path) -> SkillModel:
        """Read a model written by :meth:`save`."""
        stem = Path(stem)
        meta_path = stem.with_suffix(".json")
        try:
            meta = json.loads(meta_path.read_text())
            arrays = dict(np.load(stem.with_suffix(".npz")))
        except FileNotFoundError as err:
            raise InputError(err.filename, "file", "a model file (run the models stage)",
                             "no such file") from None
        if meta.get("format_version") != FORMAT_VERSION:
            raise InputError(meta_path, "format_version", str(FORMAT_VERSION),
                             repr(meta.get("format_version")))
        promp = ProMP(meta["n_basis"], meta["basis_overlap"], arrays["mean_w"], arrays["cov_w"],
                      arrays["noise_var"], meta["joint"])
        cov = arrays["stage_cov"]
        return cls(meta["representation"], tuple(meta["columns"]), arrays["center"],
                   arrays["scale"], arrays["phase"], arrays["mean_traj"], promp,
                   arrays["bounds"], StageGaussians(arrays["stage_mean"], cov,
                                                    np.linalg.cholesky(cov)),
                   arrays["likelihood_dims"], arrays["condition_dims"], meta["obs_var"],
                   meta["depth_m"], meta["rotation_encoding"])


def fit_skill_model(aligned: AlignedSet, name: str, models: ModelsParams,
                    method: MethodParams, depth: float,
                    encoding: str | None = None) -> SkillModel:
    """Fit ProMP, time stages and stage Gaussians to an aligned set.

    With ``method.use_alpha`` false, α (geometric only) is left out of the stage
    segmentation, the stage likelihood and the conditioning (docs/readings.md).
    """
    rep = representation(name, encoding)
    D = aligned.Y.shape[2]
    used = np.ones(D, bool)
    if rep.alpha_index is not None and not method.use_alpha:
        used[rep.alpha_index] = False
    flat = aligned.Y.reshape(-1, D)
    center, scale = flat.mean(axis=0), np.maximum(flat.std(axis=0), 1e-12)
    Z = (aligned.Y - center) / scale
    mean_traj = Z.mean(axis=0)
    promp = ProMP.fit(aligned.phase, Z, models.n_basis, models.basis_overlap, models.ridge,
                      models.weight_regulariser, models.joint)
    bounds = segment(mean_traj[:, used], aligned.phase, models.l_thre, models.t_thre)
    stages = fit_stage_gaussians(Z[:, :, used], bounds,
                                 max(method.stage_cov_floor, MIN_STAGE_FLOOR))
    return SkillModel(name, tuple(rep.columns), center, scale, aligned.phase,
                      mean_traj, promp, bounds, stages, used, used.copy(), models.obs_var, depth,
                      encoding if name == "cartesian" else None)
