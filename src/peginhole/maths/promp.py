"""Probabilistic movement primitives (Eqs. 10-11; Paraschos et al. 2013, 2018).

Each dimension ``k`` of a trajectory is ``y_k(t) = Φ(t)^T w_k + ε``, with ``n``
normalised Gaussian radial basis functions on phase ``t ∈ [0, 1]``. Per demonstration
the weights are fitted by ridge regression, and the weight distribution
``N(μ_w, Σ_w)`` by maximum likelihood over the demonstrations plus a small diagonal
regulariser. Dimensions are independent by default (the paper); ``joint=True`` fits
one covariance over all dimensions' weights, coupling them.

Basis: centres ``c_i = linspace(0, 1, n)``, ``b_i(t) = exp(-(t - c_i)² / (2h))`` with
``h = -1 / (8 n² ln(overlap))`` (the activation of a basis function at ``1/(2n)`` from
its centre equals ``overlap``), normalised to sum to one at every phase. This is the
parametrisation of the ``movement_primitives`` library, the test oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_SMALL_BASIS: dict[tuple[bytes, tuple[int, ...], int, float], np.ndarray] = {}
_SMALL_BASIS_LIMIT = 4096


def basis(phase: np.ndarray, n_basis: int, overlap: float) -> np.ndarray:
    """Normalised RBF activations ``(T, n_basis)`` at phases ``(T,)`` in [0, 1].

    Calls with a few phases (a controller's one state, at the same stage phases step
    after step) are answered from a cache; the cached arrays are read-only.
    """
    phase = np.asarray(phase, dtype=float)
    key = None
    if phase.size <= 4:
        key = (phase.tobytes(), phase.shape, n_basis, float(overlap))
        hit = _SMALL_BASIS.get(key)
        if hit is not None:
            return hit
    centres = np.linspace(0.0, 1.0, n_basis)
    h = -1.0 / (8.0 * n_basis**2 * np.log(overlap))
    act = np.exp(-((phase[..., None] - centres) ** 2) / (2.0 * h))
    act /= act.sum(axis=-1, keepdims=True)
    if key is not None:
        if len(_SMALL_BASIS) >= _SMALL_BASIS_LIMIT:
            _SMALL_BASIS.clear()
        act.setflags(write=False)
        _SMALL_BASIS[key] = act
    return act


def ridge_weights(phi: np.ndarray, Y: np.ndarray, ridge: float) -> np.ndarray:
    """Ridge-regression weights per demonstration and dimension.

    Parameters
    ----------
    phi : (T, n) basis activations at the demonstrations' phases.
    Y : (N, T, D) aligned demonstrations.
    ridge : λ of ``(Φ^T Φ + λ I)^-1 Φ^T y``.

    Returns
    -------
    (N, D, n) weights.
    """
    A = phi.T @ phi + ridge * np.eye(phi.shape[1])
    rhs = np.einsum("tn,itd->ndi", phi, Y).reshape(phi.shape[1], -1)
    w = np.linalg.solve(A, rhs).reshape(phi.shape[1], Y.shape[2], Y.shape[0])
    return np.transpose(w, (2, 1, 0))


@dataclass(frozen=True)
class ProMP:
    """A fitted ProMP over ``D`` dimensions with ``n`` basis functions each.

    Attributes
    ----------
    n_basis, overlap : the basis (see module doc).
    mean_w : (D, n) weight means.
    cov_w : (D, n, n) per-dimension weight covariances, or ``(D n, D n)`` when joint
        (dimension-major: index ``d * n + i``).
    noise_var : (D,) observation noise variance per dimension (MLE of the residuals).
    joint : whether ``cov_w`` couples the dimensions.
    """

    n_basis: int
    overlap: float
    mean_w: np.ndarray
    cov_w: np.ndarray
    noise_var: np.ndarray
    joint: bool = False

    @property
    def n_dims(self) -> int:
        return self.mean_w.shape[0]

    @classmethod
    def fit(
        cls,
        phase: np.ndarray,
        Y: np.ndarray,
        n_basis: int,
        overlap: float = 0.7,
        ridge: float = 1e-8,
        regulariser: float = 1e-10,
        joint: bool = False,
    ) -> ProMP:
        """Fit to aligned demonstrations ``Y (N, T, D)`` sampled at ``phase (T,)``.

        ``regulariser`` is added to the diagonal of the weight covariance.
        """
        Y = np.asarray(Y, dtype=float)
        phi = basis(phase, n_basis, overlap)
        W = ridge_weights(phi, Y, ridge)  # (N, D, n)
        mean_w = W.mean(axis=0)
        centred = W - mean_w
        if joint:
            flat = centred.reshape(len(W), -1)
            cov = flat.T @ flat / len(W) + regulariser * np.eye(flat.shape[1])
        else:
            cov = np.einsum("idn,idm->dnm", centred, centred) / len(W)
            cov = cov + regulariser * np.eye(n_basis)
        residual = Y - np.einsum("tn,idn->itd", phi, W)
        noise_var = np.mean(residual**2, axis=(0, 1))
        return cls(n_basis, overlap, mean_w, cov, noise_var, joint)

    def _dim_cov(self) -> np.ndarray:
        """Per-dimension blocks ``(D, n, n)`` of the weight covariance."""
        if not self.joint:
            return self.cov_w
        n = self.n_basis
        return np.stack([self.cov_w[d * n:(d + 1) * n, d * n:(d + 1) * n]
                         for d in range(self.n_dims)])

    def mean(self, phase: np.ndarray) -> np.ndarray:
        """Mean trajectory ``(T, D)`` at phases ``(T,)``."""
        return basis(phase, self.n_basis, self.overlap) @ self.mean_w.T

    def var(self, phase: np.ndarray, with_noise: bool = False) -> np.ndarray:
        """Marginal variance ``(T, D)`` of each dimension at phases ``(T,)``."""
        phi = basis(phase, self.n_basis, self.overlap)
        v = np.einsum("tn,dnm,tm->td", phi, self._dim_cov(), phi)
        return v + self.noise_var if with_noise else v

    def sample(self, phase: np.ndarray, n_samples: int, rng: np.random.Generator) -> np.ndarray:
        """Trajectories ``(n_samples, T, D)`` drawn from the weight distribution."""
        phi = basis(phase, self.n_basis, self.overlap)
        if self.joint:
            w = rng.multivariate_normal(self.mean_w.ravel(), self.cov_w, n_samples,
                                        method="eigh").reshape(n_samples, self.n_dims, -1)
        else:
            w = np.stack([rng.multivariate_normal(self.mean_w[d], self.cov_w[d], n_samples,
                                                  method="eigh")
                          for d in range(self.n_dims)], axis=1)
        return np.einsum("tn,sdn->std", phi, w)

    def cross_cov(self, phase_a: np.ndarray, phase_b: np.ndarray) -> np.ndarray:
        """Covariances between ``y(phase_a[b])`` and ``y(phase_b[b])``, batched.

        Returns ``(B, D)`` per-dimension covariances for independent ProMPs, or
        ``(B, D, D)`` across dimensions when joint.
        """
        pa = basis(phase_a, self.n_basis, self.overlap)  # (B, n)
        pb = basis(phase_b, self.n_basis, self.overlap)
        if not self.joint:
            return np.einsum("bn,dnm,bm->bd", pa, self.cov_w, pb)
        n, D = self.n_basis, self.n_dims
        C = self.cov_w.reshape(D, n, D, n)
        return np.einsum("bn,dnem,bm->bde", pa, C, pb)

    def condition(
        self, phase: np.ndarray, y: np.ndarray, obs_var: np.ndarray | float,
        dims: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Condition on via points, one per batch element (Paraschos et al. 2018, Eq. 5-6).

        Parameters
        ----------
        phase : (B,) via-point phases.
        y : (B, D) via-point values (entries of dimensions not in ``dims`` are ignored).
        obs_var : observation variance Σ_y, scalar or ``(D,)``.
        dims : (D,) bool, which dimensions are observed (default: all).

        Returns
        -------
        mean_w : (B, D, n) conditioned weight means.
        cov_w : (B, D, n, n), or ``(B, D n, D n)`` when joint, conditioned covariances.
        """
        phase = np.atleast_1d(np.asarray(phase, dtype=float))
        y = np.atleast_2d(np.asarray(y, dtype=float))
        obs = np.ones(self.n_dims, bool) if dims is None else np.asarray(dims, bool)
        s_y = np.broadcast_to(np.asarray(obs_var, dtype=float), (self.n_dims,))
        phi = basis(phase, self.n_basis, self.overlap)  # (B, n)
        B, n, D = len(phase), self.n_basis, self.n_dims
        if not self.joint:
            sphi = np.einsum("dnm,bm->bdn", self.cov_w, phi)  # Σ_w φ, (B, D, n)
            innov_var = np.einsum("bn,bdn->bd", phi, sphi) + s_y  # (B, D)
            resid = y - phi @ self.mean_w.T  # (B, D)
            gain = np.where(obs, 1.0 / innov_var, 0.0)
            mean_w = self.mean_w + sphi * (gain * resid)[..., None]
            cov_w = self.cov_w - np.einsum("bdn,bdm,bd->bdnm", sphi, sphi, gain)
            return mean_w, cov_w
        Psi = np.zeros((B, D * n, D))  # block basis at the via points
        for d in range(D):
            Psi[:, d * n:(d + 1) * n, d] = phi
        Psi = Psi[:, :, obs]
        SPsi = self.cov_w @ Psi  # (B, Dn, k)
        S = np.swapaxes(Psi, 1, 2) @ SPsi + np.diag(s_y[obs])  # (B, k, k)
        resid = y[:, obs] - np.einsum("bwk,w->bk", Psi, self.mean_w.ravel())
        K = np.swapaxes(np.linalg.solve(S, np.swapaxes(SPsi, 1, 2)), 1, 2)  # (B, Dn, k)
        mean_w = self.mean_w.ravel() + np.einsum("bwk,bk->bw", K, resid)
        cov_w = self.cov_w - K @ np.swapaxes(SPsi, 1, 2)
        return mean_w.reshape(B, D, n), cov_w

    def conditioned_mean(
        self, via_phase: np.ndarray, y: np.ndarray, obs_var: np.ndarray | float,
        target_phase: np.ndarray, dims: np.ndarray | None = None,
        gain_clip: tuple[float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mean at ``target_phase`` after conditioning on ``y`` at ``via_phase``, batched.

        Without forming conditioned weights: ``m(t) + G (y - m(t*))`` with the gain
        ``G = Σ(t, t*) (Σ_y + Σ(t*, t*))^-1`` (per dimension, or a matrix when joint).
        ``gain_clip`` clips the per-dimension gain (the diagonal when joint), so that
        repeated conditioning inside one stage cannot diverge (docs/readings.md).

        Parameters
        ----------
        via_phase, target_phase : (B,) phases; y : (B, D); dims : (D,) bool observed.

        Returns
        -------
        mean : (B, D) conditioned means at ``target_phase``.
        gain : (B, D) effective per-dimension gains (diagonal when joint).
        """
        via_phase = np.atleast_1d(np.asarray(via_phase, dtype=float))
        target_phase = np.atleast_1d(np.asarray(target_phase, dtype=float))
        y = np.atleast_2d(np.asarray(y, dtype=float))
        obs = np.ones(self.n_dims, bool) if dims is None else np.asarray(dims, bool)
        s_y = np.broadcast_to(np.asarray(obs_var, dtype=float), (self.n_dims,))
        m_via = self.mean(via_phase)
        m_tgt = self.mean(target_phase)
        resid = np.where(obs, y - m_via, 0.0)
        if not self.joint:
            g = self.cross_cov(target_phase, via_phase) / (
                self.cross_cov(via_phase, via_phase) + s_y)
            g = np.where(obs, g, 0.0)
            if gain_clip is not None:
                g = np.clip(g, *gain_clip)
            return m_tgt + g * resid, g
        c_tv = self.cross_cov(target_phase, via_phase)[:, :, obs]  # (B, D, k)
        c_vv = self.cross_cov(via_phase, via_phase)[:, obs][:, :, obs] + np.diag(s_y[obs])
        G = np.zeros((len(y), self.n_dims, self.n_dims))
        G[:, :, obs] = np.swapaxes(np.linalg.solve(c_vv, np.swapaxes(c_tv, 1, 2)), 1, 2)
        diag = np.einsum("bdd->bd", G).copy()
        if gain_clip is not None:
            idx = np.arange(self.n_dims)
            G[:, idx, idx] = np.clip(diag, *gain_clip)
            diag = G[:, idx, idx]
        return m_tgt + np.einsum("bde,be->bd", G, resid), diag
