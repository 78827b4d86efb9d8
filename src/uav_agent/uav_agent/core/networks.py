"""Small MLPs for the navigation policies (checkpoints stay in the kilobyte range)."""
from __future__ import annotations

import torch
from torch import nn

ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}


def mlp(in_dim: int, hidden: tuple, out_dim: int, activation: str = "tanh",
        out_gain: float = 1.0) -> nn.Sequential:
    """Linear -> act -> ... -> Linear, orthogonal init (CleanRL's layer_init)."""
    if activation not in ACTIVATIONS:
        raise ValueError(f"activation: must be one of {sorted(ACTIVATIONS)}, got {activation!r}")
    layers, d = [], in_dim
    for h in hidden:
        lin = nn.Linear(d, int(h))
        nn.init.orthogonal_(lin.weight, gain=2 ** 0.5)
        nn.init.zeros_(lin.bias)
        layers += [lin, ACTIVATIONS[activation]()]
        d = int(h)
    out = nn.Linear(d, out_dim)
    nn.init.orthogonal_(out.weight, gain=out_gain)
    nn.init.zeros_(out.bias)
    layers.append(out)
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    """PPO: separate actor (logits over the action set) and critic (state value) MLPs. The
    critic may read more than the actor (critic_dim: MAPPO's team view, ppo.team_view)."""

    def __init__(self, obs_dim: int, n_actions: int, hidden=(64, 64), activation: str = "tanh",
                 critic_dim: int | None = None):
        super().__init__()
        self.actor = mlp(obs_dim, hidden, n_actions, activation, out_gain=0.01)
        self.critic = mlp(critic_dim or obs_dim, hidden, 1, activation, out_gain=1.0)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Categorical:
        return torch.distributions.Categorical(logits=self.actor(obs), validate_args=False)  # NaN logits still fail in sample()


class QNetwork(nn.Module):
    """DQN: one Q value per action."""

    def __init__(self, obs_dim: int, n_actions: int, hidden=(64, 64), activation: str = "relu"):
        super().__init__()
        self.q = mlp(obs_dim, hidden, n_actions, activation, out_gain=1.0)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.q(obs)


# which sub-module of each network acts greedily at evaluation
HEADS = {"ppo": "actor", "dqn": "q"}


def build_network(algo: str, obs_dim: int, n_actions: int, hidden, activation: str,
                  critic_dim: int | None = None) -> nn.Module:
    if algo == "ppo":
        return ActorCritic(obs_dim, n_actions, tuple(hidden), activation, critic_dim)
    if algo == "dqn":
        return QNetwork(obs_dim, n_actions, tuple(hidden), activation)
    raise ValueError(f"algo: must be 'ppo' or 'dqn', got {algo!r}")
