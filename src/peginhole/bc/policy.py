"""The BC policy: an MLP from the 7-number state to the 6-number action (SPEC §4).

Six hidden layers of 100 units (the paper), ReLU, standardised inputs and outputs
(the normalisation lives in the model, the datasets stay SI), MSE loss, Adam, a
validation split and early stopping; deterministic on the CPU for a fixed seed.
"""

from __future__ import annotations

import copy
import json
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from peginhole.config import ControlParams, TrainParams
from peginhole.control.actions import clip_action


class Policy(nn.Module):
    """MLP with input and output standardisation built in.

    ``forward`` maps states ``(B, 7)`` (SI units) to actions ``(B, 6)`` (SI units).
    """

    def __init__(self, hidden_layers: int, hidden_units: int):
        super().__init__()
        layers: list[nn.Module] = []
        width = 7
        for _ in range(hidden_layers):
            layers += [nn.Linear(width, hidden_units), nn.ReLU()]
            width = hidden_units
        layers.append(nn.Linear(width, 6))
        self.net = nn.Sequential(*layers)
        self.register_buffer("x_mean", torch.zeros(7, dtype=torch.float64))
        self.register_buffer("x_std", torch.ones(7, dtype=torch.float64))
        self.register_buffer("y_mean", torch.zeros(6, dtype=torch.float64))
        self.register_buffer("y_std", torch.ones(6, dtype=torch.float64))

    def normalised(self, x: torch.Tensor) -> torch.Tensor:
        """Standardised prediction for standardised inputs (used for the loss)."""
        return self.net(x)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        x = ((state.double() - self.x_mean) / self.x_std).float()  # (B, 7)
        return self.net(x).double() * self.y_std + self.y_mean  # (B, 6)


def _standardisation(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return a.mean(axis=0), np.maximum(a.std(axis=0), 1e-9)


def train_policy(states: np.ndarray, actions: np.ndarray, cfg: TrainParams, seed: int
                 ) -> tuple[Policy, list[dict[str, float]]]:
    """Fit a :class:`Policy` to ``states (N, 7)`` and ``actions (N, 6)``.

    The validation split, the initialisation and the batch order all come from
    generators seeded with ``seed``. Returns the policy at the epoch of the lowest
    validation loss and the per-epoch curve (``epoch, train_loss, val_loss``, MSE in
    standardised units).
    """
    torch.set_num_threads(cfg.threads)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(states))
    n_val = max(1, round(cfg.val_fraction * len(states)))
    val, tr = order[:n_val], order[n_val:]
    x_mean, x_std = _standardisation(states[tr])
    y_mean, y_std = _standardisation(actions[tr])
    X = torch.tensor((states - x_mean) / x_std, dtype=torch.float32)
    Y = torch.tensor((actions - y_mean) / y_std, dtype=torch.float32)
    torch.manual_seed(seed)
    policy = Policy(cfg.hidden_layers, cfg.hidden_units)
    for name, value in (("x_mean", x_mean), ("x_std", x_std), ("y_mean", y_mean),
                        ("y_std", y_std)):
        getattr(policy, name).copy_(torch.tensor(value, dtype=torch.float64))
    opt = torch.optim.Adam(policy.net.parameters(), lr=cfg.learning_rate)
    gen = torch.Generator().manual_seed(seed)
    tr_t, val_t = torch.tensor(tr), torch.tensor(val)
    best, best_state, stale, curve = np.inf, None, 0, []
    for epoch in range(cfg.max_epochs):
        policy.train()
        perm = tr_t[torch.randperm(len(tr_t), generator=gen)]
        total = 0.0
        for start in range(0, len(perm), cfg.batch_size):
            b = perm[start:start + cfg.batch_size]
            loss = nn.functional.mse_loss(policy.normalised(X[b]), Y[b])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        policy.eval()
        with torch.no_grad():
            val_loss = float(nn.functional.mse_loss(policy.normalised(X[val_t]), Y[val_t]))
        curve.append({"epoch": epoch, "train_loss": total / len(perm), "val_loss": val_loss})
        if val_loss < best:
            best, best_state, stale = val_loss, copy.deepcopy(policy.state_dict()), 0
        else:
            stale += 1
            if stale >= cfg.patience:
                break
    policy.load_state_dict(best_state)
    policy.eval()
    return policy, curve


def save_policy(policy: Policy, folder: Path, cfg: TrainParams) -> None:
    """Write ``weights.pt`` (state dict), ``policy.pt`` (TorchScript), ``policy.json``."""
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(policy.state_dict(), folder / "weights.pt")
    with warnings.catch_warnings():  # TorchScript is deprecated in torch 2.13 but still works
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.jit.script(policy).save(str(folder / "policy.pt"))
    (folder / "policy.json").write_text(json.dumps({"format_version": 1, **asdict(cfg)},
                                                   indent=2) + "\n")


def load_policy(folder: Path) -> Policy:
    """Rebuild a :class:`Policy` from ``weights.pt`` and ``policy.json``."""
    meta: dict[str, Any] = json.loads((folder / "policy.json").read_text())
    policy = Policy(meta["hidden_layers"], meta["hidden_units"])
    policy.load_state_dict(torch.load(folder / "weights.pt", weights_only=True))
    policy.eval()
    return policy


class PolicyController:
    """A BC policy as a controller: state ``(7,)`` → clipped action ``(6,)``.

    Picklable (it carries the folder, and loads the weights lazily in each process).
    """

    def __init__(self, folder: Path, control: ControlParams):
        self.folder = Path(folder)
        self.control = control
        self._policy: Policy | None = None

    def __getstate__(self) -> dict[str, Any]:
        return {"folder": self.folder, "control": self.control, "_policy": None}

    def reset(self) -> None:
        """Stateless."""

    def __call__(self, state: np.ndarray) -> np.ndarray:
        if self._policy is None:
            torch.set_num_threads(1)
            self._policy = load_policy(self.folder)
        with torch.no_grad():
            a = self._policy(torch.as_tensor(np.asarray(state, dtype=np.float64)[None]))
        return clip_action(a.numpy(), self.control)[0]
