"""Greedy navigation policies from checkpoints: load_policy(name | path) -> Policy.

Checkpoint = files side by side: NAME.pt (the torch state_dict of the trained network),
NAME.json (the config that made it: algorithm, action set, obs dim, hidden sizes,
activation, training seed and steps, grid/density, scenario, metrics) and NAME.npz (the
acting head's weights, exported from NAME.pt when it is saved). Shipped names live in
uav_agent/data/checkpoints/. act() runs the MLP in numpy: a single row costs microseconds,
far less than torch's per-call overhead; and load_policy reads NAME.npz when it is there,
so a UAV agent process never imports torch (1.4 s and ~180 MB per process).
The baselines (baselines.py) load by name too; every policy carries its ObservationSpec
(`obs_spec`), so a caller can check_compatible it against the observation it will feed.
"""
from __future__ import annotations

import hashlib
import json
import pathlib

import numpy as np

from sim_world.core.observation import DEFAULT_RADIUS, ObservationSpec, check_compatible

from .baselines import BASELINES, make_baseline

CHECKPOINT_DIR = pathlib.Path(__file__).resolve().parent.parent / "data" / "checkpoints"
# Checkpoints under CHECKPOINT_DIR. `local`: the paper's o_t, the default of every method, node
# and CLI (make checkpoints-local). `bfs_oracle`: the whole-map BFS progress, a labelled reference.
LOCAL_SHIPPED = ("ppo8_local", "ppo4_local", "dqn8_local", "dqn4_local")
ORACLE_SHIPPED = ("ppo4_oracle", "ppo8_oracle", "dqn4_oracle", "dqn8_oracle")
SHIPPED = LOCAL_SHIPPED + ORACLE_SHIPPED
DEFAULT_POLICY = "ppo8_local"
# the oracle checkpoints' names before the rename: refused, naming the new ones
RENAMED = {old: f"{old}_oracle" for old in ("ppo4", "ppo8", "dqn4", "dqn8")}
BASELINE_NAMES = tuple(BASELINES)
POLICY_NAMES = SHIPPED + BASELINE_NAMES  # every name load_policy takes


class Policy:
    """Deterministic greedy policy: argmax of the actor logits (PPO) or of Q (DQN)."""

    def __init__(self, layers, activation: str, meta: dict):
        self.layers = [(np.ascontiguousarray(w.T, dtype=np.float32), b.astype(np.float32))
                       for w, b in layers]
        self._act = np.tanh if activation == "tanh" else (lambda x: np.maximum(x, 0.0))
        self.meta = dict(meta)
        self.algo = meta["algo"]
        self.action_set = int(meta["action_set"])
        self.obs_dim = int(meta["obs_dim"])
        self.obs_spec = ObservationSpec.from_meta(meta)
        self.name = meta.get("name", "")

    @property
    def n_actions(self) -> int:
        return self.layers[-1][1].shape[0]

    def scores(self, obs: np.ndarray) -> np.ndarray:
        """Logits or Q values, (B, n_actions) for (B, obs_dim)."""
        h = obs
        last = len(self.layers) - 1
        for k, (w, b) in enumerate(self.layers):
            h = h @ w + b
            if k < last:
                h = self._act(h)
        return h

    def act(self, obs: np.ndarray):
        """Greedy action: int for one (obs_dim,) observation, (B,) int64 for (B, obs_dim)."""
        o = np.asarray(obs, dtype=np.float32)
        if o.shape[-1] != self.obs_dim or o.ndim not in (1, 2):
            raise ValueError(f"obs: shape must be ({self.obs_dim},) or (B, {self.obs_dim}), got {o.shape}")
        if o.ndim == 1:
            return int(np.argmax(self.scores(o[None])[0]))
        return np.argmax(self.scores(o), axis=1).astype(np.int64)


def save_checkpoint(model, meta: dict, out_dir, name: str) -> pathlib.Path:
    """Write NAME.pt (state_dict), NAME.json (meta + name) and NAME.npz (the acting head);
    returns the .pt path."""
    import torch

    for key in META_KEYS:
        if key not in meta:
            raise ValueError(f"meta: missing {key!r}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pt = out / f"{name}.pt"
    torch.save(model.state_dict(), pt)
    (out / f"{name}.json").write_text(json.dumps({**meta, "name": name}, indent=1, default=str) + "\n")
    export_head(pt)
    return pt


def export_head(pt) -> pathlib.Path:
    """NAME.npz beside NAME.pt: the acting head's layers (w0, b0, w1, b1, ...) from the state_dict."""
    pt = pathlib.Path(pt)
    net, meta = load_network(pt)
    arrays = {}
    for k, (w, b) in enumerate(_head_layers(net, meta)):
        arrays[f"w{k}"], arrays[f"b{k}"] = w, b
    np.savez(pt.with_suffix(".npz"), source_sha256=np.array(_sha256(pt)), **arrays)
    return pt.with_suffix(".npz")


def _sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _resolve(name_or_path) -> pathlib.Path:
    s = str(name_or_path)
    if s in RENAMED:
        raise ValueError(f"policy: {s!r} is now {RENAMED[s]!r} (it reads the bfs_oracle observation, the "
                         f"whole-map BFS progress); the paper's o_t is {s}_local")
    if s in SHIPPED:
        return CHECKPOINT_DIR / f"{s}.pt"
    p = pathlib.Path(s)
    if p.suffix in (".json", ".npz"):   # the files train writes beside NAME.pt
        p = p.with_suffix(".pt")
    elif p.suffix != ".pt":
        p = p.with_name(p.name + ".pt")
    if not p.exists():
        raise ValueError(f"policy: {s!r} is neither a name {POLICY_NAMES} nor a checkpoint path")
    return p


def fit_spec(policy, action_set: int, mode: str | None = None, radius: int | None = None) -> ObservationSpec:
    """The ObservationSpec to feed `policy` where the scenario flies `action_set` (and, when
    given, the wanted mode and radius): its checkpoint's own, once check_compatible has
    refused a checkpoint that does not fit (naming both). The agent node, the runner and
    `evaluate` all ask here before flying a policy (one with no obs_spec reads the default, local)."""
    own = getattr(policy, "obs_spec", ObservationSpec())
    wanted = ObservationSpec(mode or own.mode, radius if mode or radius else own.radius, int(action_set))
    try:
        check_compatible(ObservationSpec(own.mode, own.radius, int(policy.action_set)), wanted)
    except ValueError as err:
        raise ValueError(f"policy: {getattr(policy, 'name', '') or 'the checkpoint'}: {err}") from None
    return wanted


def require_mode(policy, mode: str) -> None:
    """Refuse a policy whose observation mode is not the one a method or node asks for,
    naming both (obs_mode: the oracle flies only where it is asked for by name)."""
    own = getattr(policy, "obs_spec", ObservationSpec()).mode
    if own != mode:
        raise ValueError(f"obs_mode: {mode!r} is asked for, but policy {getattr(policy, 'name', '') or '?'} "
                         f"reads {own!r}")


META_KEYS = ("algo", "action_set", "obs_dim", "hidden", "activation")


def _meta(pt: pathlib.Path) -> dict:
    path = pt.with_suffix(".json")
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"policy: {pt.name}: its metadata {path.name} is unreadable ({err})") from None
    missing = [k for k in META_KEYS if not isinstance(meta, dict) or k not in meta]
    if missing:
        raise ValueError(f"policy: {pt.name}: its metadata {path.name} lacks {', '.join(missing)}")
    ObservationSpec.from_meta(meta)  # a recorded obs_dim that its mode cannot have fails here
    return meta


def load_network(name_or_path):
    """(torch module with the state_dict loaded, meta dict)."""
    import torch

    from .networks import build_network

    pt = _resolve(name_or_path)
    meta = _meta(pt)
    net = build_network(meta["algo"], int(meta["obs_dim"]), int(meta["action_set"]),
                        meta["hidden"], meta["activation"], meta.get("critic_dim"))
    net.load_state_dict(torch.load(pt, map_location="cpu", weights_only=True))
    return net, meta


def _head_layers(net, meta: dict) -> list:
    import torch

    from .networks import HEADS

    head = getattr(net, HEADS[meta["algo"]])
    return [(m.weight.detach().numpy(), m.bias.detach().numpy())
            for m in head if isinstance(m, torch.nn.Linear)]


def policy_from_network(net, meta: dict) -> Policy:
    return Policy(_head_layers(net, meta), meta["activation"], meta)


def load_policy(name_or_path, *, action_set: int = 8, radius: int = DEFAULT_RADIUS, seed: int = 0):
    """A shipped name (SHIPPED) or a path to NAME.pt / NAME.json:
    from NAME.npz when it was exported from this very NAME.pt (no torch), else from the
    state_dict. A baseline name ("greedy_direction", "greedy_geodesic", "random") builds
    that baseline for action_set (radius: greedy_direction's window; seed: random's)."""
    if str(name_or_path) in BASELINE_NAMES:
        return make_baseline(str(name_or_path), action_set, radius, seed)
    pt = _resolve(name_or_path)
    npz = pt.with_suffix(".npz")
    layers = None
    if npz.exists():
        with np.load(npz) as f:
            if str(f["source_sha256"]) == _sha256(pt):
                layers = [(f[f"w{k}"], f[f"b{k}"]) for k in range(sum(n.startswith("w") for n in f.files))]
    if layers is not None:
        meta = _meta(pt)
        return Policy(layers, meta["activation"], meta)
    net, meta = load_network(pt)
    return policy_from_network(net, meta)
