"""The controller of Section 4.1 (Fig. 5, Fig. 6): a convolutional autoencoder of the velocity
field whose encoder E feeds, with the rigid, jet and task features, an MLP that gives the mean of
a Gaussian policy; and the value network TRPO's advantages need.

Observations are dicts: ``field`` (B, 2, ny, nx) float32, the cell-centred velocity (u, v) in m/s
with row 0 at the floor (zero outside a liquid), and ``features`` (B, F) float32. The networks read
them compressed (:meth:`Policy.compress`): the field average-pooled as the encoder's first layer
(``small``; ``paper`` keeps the full field), so a rollout stores, and every later pass reads, the
pooled field. Both are then normalised by running statistics that live in the modules' buffers,
so they are saved with the policy.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from fluidrl.rl.config import PolicyConfig

_ACT = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


class RunningNorm(nn.Module):
    """Running mean and variance over the leading axis (Chan et al.'s parallel update), as buffers.

    ``shape`` is the shape statistics are kept at; a field keeps one scalar per channel
    (``shape=(2, 1, 1)``), the features one per entry.
    """

    def __init__(self, shape: tuple[int, ...], reduce_dims: tuple[int, ...] = (0,), clip: float = 10.0, center: bool = True):
        super().__init__()
        self.register_buffer("mean", torch.zeros(shape, dtype=torch.float64))
        self.register_buffer("var", torch.ones(shape, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))
        self.reduce_dims, self.clip, self.center = reduce_dims, clip, center

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        n = x.numel() / max(1, int(np.prod(self.mean.shape)))
        # torch accumulates a float32 reduction in float64 on the CPU: no float64 copy of the batch
        var, mean = torch.var_mean(x, dim=self.reduce_dims, correction=0, keepdim=True)
        mean = mean.to(torch.float64).reshape(self.mean.shape)
        var = var.to(torch.float64).reshape(self.var.shape)
        total = self.count + n
        d = mean - self.mean
        self.mean += d * n / total
        self.var.copy_((self.var * self.count + var * n + d * d * self.count * n / total) / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        m = self.mean.to(x.dtype) if self.center else 0.0
        y = (x - m) / torch.sqrt(self.var.to(x.dtype) + 1e-8)
        return y.clamp(-self.clip, self.clip)


def _mlp(sizes: list[int], act: type[nn.Module], out: int, out_gain: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        lin = nn.Linear(a, b)
        nn.init.orthogonal_(lin.weight, math.sqrt(2))
        nn.init.zeros_(lin.bias)
        layers += [lin, act()]
    last = nn.Linear(sizes[-1], out)
    nn.init.orthogonal_(last.weight, out_gain)
    nn.init.zeros_(last.bias)
    return nn.Sequential(*layers, last)


def _conv_out(n: int, stride: int) -> int:
    return (n + stride - 1) // stride   # "same" padding


class FieldAutoencoder(nn.Module):
    """Encoder E and mirrored decoder D of the (compressed, normalised) velocity field, Eq. 3.

    ``small``: the field average-pooled by ``pool`` (:meth:`compress`, applied once to an
    observation), then 3 x 3 stride-2 convolutions with ``channels`` filters, then fc0; D
    reconstructs the pooled field. ``paper``: Fig. 6, convolutions (kernel, filters, stride) with
    "same" padding on the full field, then fc0; D mirrors them with transposed convolutions and
    reconstructs the full field. The target of Eq. 3 is E's input.
    """

    def __init__(self, cfg: PolicyConfig, field_shape: tuple[int, int, int]):
        super().__init__()
        act = _ACT[cfg.activation]
        c, ny, nx = field_shape
        if cfg.encoder == "small":
            self.pool = nn.AvgPool2d(cfg.pool, ceil_mode=True) if cfg.pool > 1 else nn.Identity()
            ny, nx = _conv_out(ny, cfg.pool), _conv_out(nx, cfg.pool)
            spec = [(3, ch, 2) for ch in cfg.channels]
        else:
            self.pool = nn.Identity()
            spec = [tuple(s) for s in cfg.conv]
        self.target_shape = (c, ny, nx)
        enc: list[nn.Module] = []
        dec: list[nn.Module] = []
        shapes = [(c, ny, nx)]
        for k, ch, s in spec:
            cin = shapes[-1][0]
            enc += [nn.Conv2d(cin, ch, k, s, k // 2), act()]
            shapes.append((ch, _conv_out(shapes[-1][1], s), _conv_out(shapes[-1][2], s)))
        for layer in reversed(range(len(spec))):   # mirrored: layer l maps its output back to its input
            k, ch, s = spec[layer]
            dec.append(nn.ConvTranspose2d(ch, shapes[layer][0], k, s, k // 2, output_padding=s - 1))
            if layer > 0:
                dec.append(act())
        self.conv_shape = shapes[-1]
        flat = int(np.prod(self.conv_shape))
        self.encoder = nn.Sequential(*enc, nn.Flatten(), nn.Linear(flat, cfg.features), act())
        self.decoder_fc = nn.Sequential(nn.Linear(cfg.features, flat), act())
        self.decoder_conv = nn.Sequential(*dec)

    def compress(self, field: torch.Tensor) -> torch.Tensor:
        """(B, 2, ny, nx) -> (B, 2, ny', nx'): the raw field as E reads it (pooled for ``small``)."""
        return self.pool(field)

    def encode(self, field: torch.Tensor) -> torch.Tensor:
        """z = E(x) of a compressed, normalised field x."""
        return self.encoder(field)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        x = self.decoder_fc(z).reshape(-1, *self.conv_shape)
        x = self.decoder_conv(x)
        return x[..., : self.target_shape[1], : self.target_shape[2]]

    def loss(self, field: torch.Tensor) -> torch.Tensor:
        """Eq. 3 per sample and cell of a compressed, normalised field u: mean of (D(E(u)) - u)^2."""
        return ((self.decode(self.encode(field)) - field) ** 2).mean()


class Policy(nn.Module):
    """pi(a | s, theta): Gaussian with mean MLP([E(u), features]) and a state-independent log-std.

    Parameters split into ``encoder_parameters`` (theta_E; the decoder's are the autoencoder's
    own) and ``head_parameters`` (theta_MLP and the log-std); the value network is separate.
    """

    def __init__(self, cfg: PolicyConfig, obs_shapes: dict[str, tuple[int, ...]], action_dim: int = 3, obs_clip: float = 10.0):
        super().__init__()
        self.cfg = cfg
        self.obs_shapes = {k: tuple(v) for k, v in obs_shapes.items()}
        act = _ACT[cfg.activation]
        n_feat = self.obs_shapes["features"][0]
        self.feature_norm = RunningNorm((n_feat,), clip=obs_clip)
        self.uses_field = cfg.encoder != "none"
        if self.uses_field:
            if "field" not in self.obs_shapes:
                raise ValueError("policy.encoder needs the velocity field: use scene.observation=field or policy=mlp")
            # one scale per channel of the compressed field: (u, v) in 2D, (h, u, v) for shallow water
            self.field_norm = RunningNorm((self.obs_shapes["field"][0], 1, 1), reduce_dims=(0, 2, 3), clip=obs_clip,
                                          center=False)
            self.autoencoder = FieldAutoencoder(cfg, self.obs_shapes["field"])
            n_in = cfg.features + n_feat
        else:
            n_in = n_feat
        self.n_in = n_in
        self.mlp = _mlp([n_in, *cfg.hidden], act, action_dim, 0.01)
        if cfg.mean_init:
            if len(cfg.mean_init) != action_dim:
                raise ValueError(f"policy.mean_init has {len(cfg.mean_init)} values; the action has {action_dim} outputs")
            with torch.no_grad():
                self.mlp[-1].bias.copy_(torch.tensor(cfg.mean_init, dtype=torch.float32))
        init = list(cfg.log_std_init)
        if len(init) not in (1, action_dim):
            raise ValueError(f"policy.log_std_init has {len(init)} values; the action has {action_dim} outputs")
        self.log_std = nn.Parameter(torch.tensor(init * action_dim if len(init) == 1 else init, dtype=torch.float32))
        self.value = _mlp([n_in, *cfg.value_hidden], act, 1, 1.0)

    # -- parameter groups --------------------------------------------------------------------
    def encoder_parameters(self) -> list[nn.Parameter]:
        return list(self.autoencoder.encoder.parameters()) if self.uses_field else []

    def head_parameters(self) -> list[nn.Parameter]:
        return [*self.mlp.parameters(), self.log_std]

    def policy_parameters(self, update_encoder: bool) -> list[nn.Parameter]:
        """theta of the TRPO step: (theta_E, theta_MLP, log-std) or (theta_MLP, log-std)."""
        return (self.encoder_parameters() if update_encoder else []) + self.head_parameters()

    # -- forward -------------------------------------------------------------------------------
    def compress(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The observation as the networks read it (what a rollout stores): the field pooled as
        the encoder's first layer, unnormalised; the features as they are."""
        if not self.uses_field or "field" not in obs:
            return obs
        return {**obs, "field": self.autoencoder.compress(obs["field"])}

    def normalized_field(self, field: torch.Tensor) -> torch.Tensor:
        """E's input from a compressed field."""
        return self.field_norm(field)

    def latent_of_compressed(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """s-bar of Section 4.1 from a compressed observation: (B, n_in) = [E(u), normalised features]."""
        f = self.feature_norm(obs["features"])
        if not self.uses_field:
            return f
        return torch.cat([self.autoencoder.encode(self.normalized_field(obs["field"])), f], dim=1)

    def latent(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """s-bar of an observation as the environment gives it."""
        return self.latent_of_compressed(self.compress(obs))

    def head(self, latent: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, log_std), each (B, A)."""
        mean = self.mlp(latent)
        return mean, self.log_std.expand_as(mean)

    def forward(self, obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        return self.head(self.latent(obs))

    def value_of_latent(self, latent: torch.Tensor) -> torch.Tensor:
        """V(s), (B,): on the same s-bar as the policy, with the encoder detached, so only the
        trust-region step and the autoencoder move theta_E."""
        return self.value(latent.detach()).squeeze(-1)

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], deterministic: bool = True, generator: torch.Generator | None = None) -> np.ndarray:
        """Actions (B, A) for the environment, clipped to [-1, 1]; the mean action by default."""
        mean, log_std = self(to_tensors(obs))
        a = mean if deterministic else mean + log_std.exp() * torch.randn(mean.shape, generator=generator)
        return a.detach().clamp(-1.0, 1.0).numpy().astype(np.float64)


def to_tensors(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.as_tensor(np.asarray(v, dtype=np.float32)) for k, v in obs.items()}


def parameter_count(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
