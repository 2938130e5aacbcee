"""Set models: team-size-invariant set actors (:class:`relay_gym.models.networks.SetActor`) in
files, and the harness policy that plays them at any K of their scenario.

``save_set_model(actor, path, ...)`` writes ``path`` (``.set.pt``: a dict of the actor's state dict
and its architecture, loaded with ``weights_only=True``) and ``<stem>.set.meta.json``
(:mod:`relay_gym.models.envelope`)::

    {"format": "relay-gym-set", "version": 1, "team_size_invariant": true,
     "scenario": "iso", "observation": "set", "action_type": "discrete",
     "n_agents_seen": [1, 3, 5], "frames_per_k": {"1": ..., "3": ...}, "arch": {...},
     "game": {...RelayConfig fields of the training game...}, "torch_version": "2.13.0",
     "extra": {...}, "warm_start": null | {"expert": "planner", ...}}

:func:`load_set_policy` plays such a file (or a run folder played by one) at any K of its
scenario (:class:`SetModelPolicy`, a :class:`~relay_gym.core.policy.BatchPolicy`). relay-eval
plays it through the model-format registry (``relay-eval --policy RUN_DIR_or_FILE.set.pt --agents
7 9 12``: format "set model", :mod:`relay_gym.models.formats`), or through the entry point
:func:`from_env`::

    RELAY_SET_MODEL=RUN_DIR relay-eval \\
        --policy relay_gym.models.set_model:from_env --agents 7 9 12 ...

Reading and describing the metadata needs no torch (the registry does it for every format);
saving, loading and playing import it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from relay_gym.core.actions import blank_actions
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.models.envelope import NOT_RECORDED, envelope, read_meta_file, save_with_metadata
from relay_gym.models.formats import format_named, meta_path

META_FORMAT = "relay-gym-set"
META_VERSION = 1
#: Suffix of a set model file: ``.set.pt``.
SUFFIX = ".set.pt"
#: Environment variable read by :func:`from_env`.
ENV_MODEL = "RELAY_SET_MODEL"


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The checked metadata beside the set model at ``path`` (``ValueError``)."""
    required = ("scenario", "observation", "action_type", "n_agents_seen", "arch")
    hint = "save set models with relay_gym.models.set_model.save_set_model"
    mp = meta_path(path)
    meta = read_meta_file(mp, META_FORMAT, META_VERSION, required, f"set model {str(path)!r}", hint)
    if meta["scenario"] not in SCENARIOS:
        raise ValueError(f"{str(mp)!r}: unknown scenario {meta['scenario']!r}")
    return meta


def describe(meta: dict[str, Any]) -> str:
    """One line about a set model from its metadata."""
    from relay_gym.models.envelope import recipe

    frames = sum(int(v) for v in (meta.get("frames_per_k") or {}).values())
    seen = ",".join(str(k) for k in meta.get("n_agents_seen", []))
    return (
        f"{meta.get('algorithm')} (set observation, {meta.get('action_type')} actions, "
        "team-size invariant), "
        f"{meta.get('scenario')}, trained on K={seen}, recipe: {recipe(meta)}, {frames} game steps"
    )


def save_set_model(
    actor: Any,
    path: str | os.PathLike,
    *,
    config: RelayConfig,
    n_agents_seen: list[int],
    frames_per_k: dict[int, int],
    extra: dict[str, Any] | None = None,
    warm_start: Any = NOT_RECORDED,
) -> Path:
    """Write the actor's weights and architecture to ``path`` (``.set.pt`` added if missing)
    and its metadata beside it (module docstring); ``config`` is the training game (any of its
    K), ``warm_start`` as for :func:`relay_gym.models.sb3.save_sb3_model`; returns the path."""
    import torch

    p = format_named("set model").model_file(path)
    fields = {
        "team_size_invariant": True,
        "framework": "relay-gym-set",
        "observation": "set",
        "action_type": actor.arch.action_type,
        "n_agents_seen": sorted({int(k) for k in n_agents_seen}),
        "frames_per_k": {str(k): int(v) for k, v in sorted(frames_per_k.items())},
        "arch": actor.arch.as_dict(),
    }
    meta = envelope(META_FORMAT, META_VERSION, config, algorithm="set-mappo", fields=fields,
                    versions={"torch_version": str(torch.__version__)}, extra=extra,
                    warm_start=warm_start)  # fmt: skip
    data = {"arch": actor.arch.as_dict(), "state_dict": actor.state_dict()}
    return save_with_metadata(p, meta_path(p), lambda tmp: torch.save(data, tmp), meta)


def _actor(path: Path) -> Any:
    import torch

    from relay_gym.models.networks import SetActor, SetArch

    data = torch.load(path, map_location="cpu", weights_only=True)
    actor = SetActor(SetArch(**data["arch"]))
    actor.load_state_dict(data["state_dict"])
    return actor.eval()


def load_set_actor(path: str | os.PathLike) -> tuple[Any, dict[str, Any]]:
    """(actor in eval mode, metadata) of the set model at ``path``: a file, or a run folder
    (its final model, else its best, else its newest checkpoint that loads)."""
    p, meta, _ = format_named("set model").open(path, None, "set model")
    return _actor(p), meta


class SetModelPolicy:
    """A set actor playing batches of games at any K of its scenario (a BatchPolicy):
    deterministic (:meth:`relay_gym.models.networks.SetActor.deterministic`) by default, else
    sampled from its own generator (continuous samples clipped to [-1, 1])."""

    def __init__(
        self,
        actor: Any,
        config: RelayConfig,
        meta: dict[str, Any] | None = None,
        deterministic: bool = True,
        seed: int | None = 0,
    ) -> None:
        import torch

        arch = actor.arch
        if (config.jammer, config.directional) != (arch.jammer, arch.directional):
            raise ValueError(
                f"set model: trained on jammer={arch.jammer}, directional={arch.directional}; "
                f"the game has scenario {config.scenario!r}"
            )
        self.actor = actor
        self.config = config
        self.meta = meta or {}
        self.action_type = arch.action_type
        self.deterministic = bool(deterministic)
        self._gen = torch.Generator().manual_seed(int(seed or 0))

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Nothing to do: the policy is memoryless."""

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """(n, K) action indices, or (n, K, 2 or 3) continuous actions; ended games get the
        blank action (index 0, or zeros)."""
        import torch

        from relay_gym.models.networks import observe

        out = blank_actions(self.config, self.action_type, engine.n_envs)
        active = np.flatnonzero(engine.active)
        if active.size == 0:
            return out
        own, ents = observe(engine, active)
        with torch.no_grad():
            if self.deterministic:
                actions = self.actor.deterministic(own, ents)
            elif self.actor.continuous:
                mean = self.actor(own, ents)
                noise = torch.randn(mean.shape, generator=self._gen)
                actions = (mean + self.actor.log_std.exp() * noise).clamp(-1.0, 1.0)
            else:
                logits = self.actor(own, ents)
                probs = torch.softmax(logits, dim=-1).reshape(-1, logits.shape[-1])
                actions = torch.multinomial(probs, 1, generator=self._gen).reshape(
                    logits.shape[:-1]
                )
        out[active] = actions.numpy()
        return out


def load_set_policy(
    path: str | os.PathLike,
    config: RelayConfig | None = None,
    deterministic: bool = True,
    seed: int | None = 0,
) -> SetModelPolicy:
    """The set model at ``path`` as a BatchPolicy for ``config`` (any K of its scenario; None:
    the training game)."""
    p, meta, config = format_named("set model").open(path, config, "set model")
    actor = _actor(p)
    if meta["scenario"] != config.scenario:
        raise ValueError(
            f"set model {str(path)!r}: trained on scenario {meta['scenario']!r}; "
            f"the game is {config.scenario!r}"
        )
    return SetModelPolicy(actor, config, meta, deterministic=deterministic, seed=seed)


#: The format registry's loader.
load_policy = load_set_policy


def from_env(config: RelayConfig, seed: int = 0) -> SetModelPolicy:
    """Entry point for ``relay-eval --policy relay_gym.models.set_model:from_env``: the set
    model named by the environment variable ``RELAY_SET_MODEL`` (a file or a run folder)."""
    path = os.environ.get(ENV_MODEL)
    if not path:
        raise ValueError(f"set model entry point: set {ENV_MODEL} to a set model file")
    return load_set_policy(path, config, seed=seed)
