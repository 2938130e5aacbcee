"""rl-zoo3 run folders as harness policies: ``relay-eval --policy LOG/ppo/relay_gym-RelayIso-v0_1``.

An rl-zoo3 run folder ``LOG/ALGO/ENV_NAME_N/`` holds the final model ``ENV_NAME.zip`` (and
``best_model.zip`` with evaluation on), and a sub-folder ``ENV_NAME/`` with ``args.yml`` (the
command line: ``algo``, ``env``, ``env_kwargs``), ``config.yml`` (the hyperparameters, with
``env_kwargs`` and ``normalize``) and, when ``normalize`` was on, ``vecnormalize.pkl``. ENV_NAME is
the env ID with ``/`` replaced by ``-``.

Only the relay IDs are accepted (:data:`relay_gym.envs.registration.ENV_IDS`): their env is the
centralized :class:`~relay_gym.envs.env.RelayEnv`, so the model plays the ``game`` view (global
state in, joint action out). The game is the ID's scenario with the ``env_kwargs`` of
``config.yml`` updated by those of ``args.yml`` (K, horizon factor, action type, ...). With
``vecnormalize.pkl`` the observations are normalized as ``VecNormalize`` does it
(``clip((obs - mean) / sqrt(var + eps), -clip_obs, clip_obs)``) before the model sees them.
rl-zoo3 env wrappers and frame stacking are refused (the harness builds observations from the
engine).
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from relay_gym.core.config import SCENARIOS, RelayConfig, config_field_names
from relay_gym.core.engine import RelayEngine

#: rl-zoo3 ``--algo`` names -> SB3 / sb3-contrib class names.
ZOO_ALGOS = {"ppo": "PPO", "a2c": "A2C", "sac": "SAC", "td3": "TD3", "ddpg": "DDPG",
             "dqn": "DQN", "tqc": "TQC", "ppo_lstm": "RecurrentPPO", "trpo": "TRPO",
             "qrdqn": "QRDQN", "ars": "ARS", "crossq": "CrossQ"}  # fmt: skip


def _params_dir(path: Path) -> Path | None:
    if not path.is_dir():
        return None
    for sub in sorted(path.iterdir()):
        if sub.is_dir() and (sub / "args.yml").is_file() and (sub / "config.yml").is_file():
            return sub
    return None


def is_zoo_run_folder(path: str | os.PathLike) -> bool:
    """Whether ``path`` is an rl-zoo3 run folder with a saved model (module docstring)."""
    p = Path(path)
    sub = _params_dir(p)
    return sub is not None and ((p / f"{sub.name}.zip").is_file() or
                                (p / "best_model.zip").is_file())  # fmt: skip


def zoo_model_file(path: str | os.PathLike) -> Path:
    """The model of the run folder: the final ``ENV_NAME.zip``, else ``best_model.zip``."""
    p = Path(path)
    sub = _params_dir(p)
    if sub is None:
        raise ValueError(f"rl-zoo3 run folder {str(p)!r}: no ENV_NAME/args.yml and config.yml")
    for name in (f"{sub.name}.zip", "best_model.zip"):
        if (p / name).is_file():
            return p / name
    raise ValueError(f"rl-zoo3 run folder {str(p)!r}: no {sub.name}.zip or best_model.zip")


def _read_yaml(path: Path) -> dict[str, Any]:
    # rl-zoo3 writes OrderedDicts as python/object tags (lists of pairs): read them as it does
    with open(path) as f:
        data = yaml.load(f, Loader=yaml.UnsafeLoader)  # noqa: S506 - the user's own run folder
    return dict(data or {})


def zoo_description(path: str | os.PathLike) -> dict[str, Any]:
    """``algorithm``, ``env_id``, ``env_kwargs``, ``vecnormalize`` (path or None) of a run."""
    p = Path(path)
    sub = _params_dir(p)
    if sub is None:
        raise ValueError(f"rl-zoo3 run folder {str(p)!r}: no ENV_NAME/args.yml and config.yml")
    args, conf = _read_yaml(sub / "args.yml"), _read_yaml(sub / "config.yml")
    for key in ("frame_stack", "env_wrapper"):
        if conf.get(key):
            raise ValueError(f"rl-zoo3 run {str(p)!r}: {key} is not supported by the harness")
    algo = str(args.get("algo", ""))
    if algo not in ZOO_ALGOS:
        raise ValueError(f"rl-zoo3 run {str(p)!r}: algo {algo!r}; allowed: {', '.join(ZOO_ALGOS)}")
    kwargs = dict(conf.get("env_kwargs") or {})
    kwargs.update(args.get("env_kwargs") or {})
    vn = sub / "vecnormalize.pkl"
    return {"algorithm": ZOO_ALGOS[algo], "env_id": str(args.get("env")), "env_kwargs": kwargs,
            "vecnormalize": vn if vn.is_file() else None}  # fmt: skip


def zoo_config(desc: dict[str, Any]) -> tuple[RelayConfig, str]:
    """The trained game and action type of an rl-zoo3 run's description."""
    from relay_gym.envs.registration import ENV_IDS

    if desc["env_id"] not in ENV_IDS:
        raise ValueError(
            f"rl-zoo3 run: env {desc['env_id']!r} is not a relay ID ({', '.join(ENV_IDS)})"
        )
    kwargs = dict(desc["env_kwargs"])
    action_type = kwargs.pop("action_type", "continuous")
    kwargs.pop("render_mode", None)
    fields = set(config_field_names())
    unknown = sorted(set(kwargs) - fields)
    if unknown:
        raise ValueError(f"rl-zoo3 run: env_kwargs {unknown} are not game parameters")
    return RelayConfig(**{**kwargs, **ENV_IDS[desc["env_id"]]}), action_type


def zoo_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """What the harness reads of an rl-zoo3 run folder, in the fields of a model's metadata
    (the game view; no ``warm_start``: rl-zoo3 does not record one)."""
    desc = zoo_description(path)
    trained, action_type = zoo_config(desc)
    return {"view": "game", "observation": "global", "with_global_state": False,
            "action_type": action_type, "n_agents": trained.n_agents,
            "scenario": trained.scenario, "algorithm": desc["algorithm"]}  # fmt: skip


class _Normalized:
    """VecNormalize's observation transform from its pickled statistics."""

    def __init__(self, path: Path) -> None:
        with open(path, "rb") as f:
            vn = pickle.load(f)  # noqa: S301 - the user's own run folder
        self.enabled = bool(getattr(vn, "norm_obs", True))
        self.mean = np.asarray(vn.obs_rms.mean, dtype=np.float64)
        self.var = np.asarray(vn.obs_rms.var, dtype=np.float64)
        self.clip = float(vn.clip_obs)
        self.eps = float(vn.epsilon)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if not self.enabled:
            return obs
        z = (obs - self.mean) / np.sqrt(self.var + self.eps)
        return np.clip(z, -self.clip, self.clip).astype(np.float32)


def load_zoo_policy(
    path: str | os.PathLike,
    config: RelayConfig | None = None,
    deterministic: bool = True,
    seed: int | None = 0,
    device: str = "cpu",
) -> Any:
    """The rl-zoo3 run folder ``path`` as a BatchPolicy for ``config`` (None: its own game)."""
    from relay_gym.models.sb3_policy import (
        RecurrentSB3Policy,
        SB3Policy,
        check_compatible,
        sb3_algorithm_class,
    )

    desc = zoo_description(path)
    trained, _ = zoo_config(desc)
    meta = zoo_metadata(path)
    if trained.scenario not in SCENARIOS:
        raise ValueError(f"rl-zoo3 run {str(path)!r}: unknown scenario {trained.scenario!r}")
    config = trained if config is None else config
    name = f"rl-zoo3 run {str(path)!r}"
    check_compatible(meta, config, name)
    model = sb3_algorithm_class(desc["algorithm"]).load(str(zoo_model_file(path)), device=device)
    cls = RecurrentSB3Policy if desc["algorithm"] == "RecurrentPPO" else SB3Policy
    policy = cls(model, meta, config, deterministic=deterministic, seed=seed, name=name)
    if desc["vecnormalize"] is not None:
        norm = _Normalized(desc["vecnormalize"])
        raw = policy.observations

        def observations(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
            return norm(raw(engine, index))

        policy.observations = observations  # type: ignore[method-assign]
    return policy
