"""Stable-Baselines3 models as harness policies: saved with metadata, loaded as a BatchPolicy.

``save_sb3_model(model, "dir/name.zip", env)`` writes the model (``model.save``) and, beside it,
``dir/name.meta.json`` (:func:`meta_path`), what the harness needs to play it, read from ``env``
(the game and the :class:`~relay_gym.core.observation_spec.ObservationSpec`)::

    {"format": "relay-gym-sb3", "version": 1, "algorithm": "PPO",
     "view": "slot" | "game", "scenario": "iso", "n_agents": 3,
     "observation": "local" | "maddpg" | "global", "with_global_state": false,
     "action_type": "continuous" | "discrete", "horizon_factor": 1.0,
     "obs_dim": 19, "team_size_invariant": false, "n_agents_seen": [3],
     "game": {...RelayConfig fields...}, "sb3_version": "2.x", "extra": {},
     "warm_start": null | {"expert": "planner", ...}}

``view`` "slot" is :func:`relay_gym.envs.sb3_vec_env.slot_vec_env` (one slot per drone, one
shared policy; the drone's ``observation``, then the global state when ``with_global_state``);
"game" is :func:`relay_gym.envs.sb3_vec_env.game_vec_env` (one slot per game: global state in,
joint action out).

:func:`load_sb3_policy` loads the model with the SB3 class named by ``algorithm`` (PPO, A2C, SAC,
TD3, DDPG, DQN, or those of :data:`CONTRIB_ALGORITHMS` with sb3-contrib installed) as an
:class:`SB3Policy` (:class:`RecurrentSB3Policy` for RecurrentPPO); a path may also be a
relay-train run folder (:mod:`relay_gym.models.run_folder`) or an rl-zoo3 one
(:mod:`relay_gym.models.zoo`, with its VecNormalize statistics). Each step it builds, for every
active game, exactly the observation the model was trained on (:mod:`relay_gym.core.observations`)
and calls ``model.predict`` once for the batch.

The layouts depend on K and the scenario (K - 1 neighbour blocks, K + 1 offsets, K drone blocks,
jammer and antenna fields, K action rows), so :func:`load_sb3_policy` refuses another K or
scenario with a ``ValueError`` naming the trained and the requested one; other game parameters
(horizon factor, sigma_p, budget, ...) are accepted. The exception is a **team-size-invariant**
model (``"team_size_invariant": true``; ``"n_agents_seen"`` the K it was trained at): a slot-view
model on the ``"set"`` observation with
:class:`relay_gym.models.networks.SetFeaturesExtractor` (:func:`team_size_invariant`), which
plays any K of its scenario.

Actions are deterministic by default; ``deterministic=False`` samples with torch's generator
forked and seeded from the policy's own seed at each step: reproducible, and the global torch
state is left untouched.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from relay_gym.core.config import RelayConfig
from relay_gym.core.observation_spec import ObservationSpec
from relay_gym.models.envelope import (  # describe: this format's one-line description
    NOT_RECORDED,
    describe,  # noqa: F401
    envelope,
    read_meta_file,
    save_with_metadata,
)
from relay_gym.models.formats import format_named
from relay_gym.models.formats import meta_path as _meta_file
from relay_gym.models.sb3_policy import (  # noqa: F401 - public names of this module too
    RecurrentSB3Policy,
    SB3Policy,
    check_compatible,
    sb3_algorithm_class,
)

META_FORMAT = "relay-gym-sb3"
META_VERSION = 1
VIEWS = ("slot", "game")
#: SB3 algorithm classes by the name saved in the metadata.
ALGORITHMS = ("PPO", "A2C", "SAC", "TD3", "DDPG", "DQN")
#: sb3-contrib classes the harness plays when sb3-contrib is installed (RecurrentPPO carries its
#: LSTM state through each episode: :class:`RecurrentSB3Policy`).
CONTRIB_ALGORITHMS = ("TQC", "RecurrentPPO", "TRPO", "QRDQN", "ARS", "CrossQ")


def model_path(path: str | os.PathLike) -> Path:
    """The ``.zip`` path of a model path given with or without the suffix, or of a run folder
    (a relay-train run's model: :meth:`relay_gym.models.formats.ModelFormat.model_file`; an
    rl-zoo3 run's model)."""
    from relay_gym.models.zoo import is_zoo_run_folder, zoo_model_file

    p = Path(path)
    if p.is_dir() and is_zoo_run_folder(p):
        return zoo_model_file(p)
    return format_named("sb3 model").model_file(p)


def meta_path(path: str | os.PathLike) -> Path:
    """The metadata file beside a model: ``dir/name.zip`` -> ``dir/name.meta.json``."""
    return _meta_file(model_path(path))


def env_description(env: Any) -> tuple[RelayConfig, ObservationSpec]:
    """The game config and observation spec of a relay SB3 VecEnv, looked up through wrappers
    (``VecNormalize``, ``VecMonitor``, ...: their ``venv`` chain); ``ValueError`` if none."""
    seen = env
    while seen is not None:
        spec = getattr(seen, "observation_spec", None)
        config = getattr(seen, "config", None)
        if isinstance(spec, ObservationSpec) and isinstance(config, RelayConfig):
            return config, spec
        seen = getattr(seen, "venv", None)
    raise ValueError(
        f"save_sb3_model: {type(env).__name__} is not a relay VecEnv (slot_vec_env or "
        "game_vec_env, possibly wrapped); pass spec= and config= instead"
    )


def team_size_invariant(model: Any, spec: ObservationSpec) -> bool:
    """Whether ``model`` plays at any K: it reads the set observation without the global state
    and every features extractor of its policy is the set extractor
    (:class:`relay_gym.models.networks.SetFeaturesExtractor`, whose weights do not depend on
    K). A set observation read by SB3's flattening MLP is K-shaped."""
    if not spec.team_size_invariant:
        return False
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    from relay_gym.models.networks import SetFeaturesExtractor

    found = [m for m in model.policy.modules() if isinstance(m, BaseFeaturesExtractor)]
    return bool(found) and all(isinstance(m, SetFeaturesExtractor) for m in found)


def save_sb3_model(
    model: Any,
    path: str | os.PathLike,
    env: Any = None,
    *,
    spec: ObservationSpec | None = None,
    config: RelayConfig | None = None,
    extra: dict[str, Any] | None = None,
    warm_start: Any = NOT_RECORDED,
) -> Path:
    """Save an SB3 ``model`` to ``path`` (``.zip`` added if missing) and its metadata beside it.

    The game and observation layout come from ``env``, the relay VecEnv the model was trained on
    (``slot_vec_env`` / ``game_vec_env``, wrappers allowed), or from ``spec`` and ``config`` when
    no env is at hand. ``extra`` is stored as is (JSON-serialisable: e.g. training steps, seed);
    ``warm_start`` (None: from scratch, or ``{"expert": ...}``) is recorded when given
    (:func:`relay_gym.models.envelope.envelope`).
    Returns the path of the ``.zip``.
    """
    if env is not None:
        if spec is not None or config is not None:
            raise ValueError("save_sb3_model: give env, or spec and config, not both")
        config, spec = env_description(env)
    elif spec is None or config is None:
        raise ValueError("save_sb3_model: give the training env, or both spec= and config=")
    if spec.view == "agent":
        raise ValueError("save_sb3_model: SB3 models use the 'slot' or 'game' view, not 'agent'")
    algorithm = type(model).__name__
    if algorithm not in ALGORITHMS + CONTRIB_ALGORITHMS:
        raise ValueError(
            f"save_sb3_model: model is a {algorithm}; allowed: "
            f"{', '.join(ALGORITHMS + CONTRIB_ALGORITHMS)}"
        )
    dim = spec.size(config)
    shape = tuple(model.observation_space.shape)
    if shape != (dim,):
        raise ValueError(
            f"save_sb3_model: the model observes shape {shape}, but {spec} of "
            f"K={config.n_agents}, {config.scenario} has ({dim},)"
        )
    import stable_baselines3

    zip_path = model_path(path)
    fields = {**spec.as_dict(), "n_agents": config.n_agents, "obs_dim": dim,
              "team_size_invariant": team_size_invariant(model, spec),
              "n_agents_seen": [config.n_agents]}  # fmt: skip
    meta = envelope(META_FORMAT, META_VERSION, config, algorithm=algorithm, fields=fields,
                    versions={"sb3_version": stable_baselines3.__version__}, extra=extra,
                    warm_start=warm_start)  # fmt: skip
    return save_with_metadata(zip_path, meta_path(zip_path), lambda tmp: model.save(str(tmp)), meta)


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The metadata saved beside the model at ``path``; ``ValueError`` if missing or invalid."""
    mp = meta_path(path)
    required = ("algorithm", "view", "scenario", "n_agents", "observation", "with_global_state",
                "action_type")  # fmt: skip
    hint = "save models with relay_gym.models.sb3.save_sb3_model"
    what = f"SB3 model {str(model_path(path))!r}"
    meta = read_meta_file(mp, META_FORMAT, META_VERSION, required, what, hint)
    if meta["algorithm"] not in ALGORITHMS + CONTRIB_ALGORITHMS:
        raise ValueError(
            f"{str(mp)!r}: algorithm {meta['algorithm']!r}; allowed: "
            f"{', '.join(ALGORITHMS + CONTRIB_ALGORITHMS)}"
        )
    try:
        spec = ObservationSpec.from_dict(meta)
    except ValueError as exc:
        raise ValueError(f"{str(mp)!r}: {exc}") from None
    if spec.view == "agent":
        raise ValueError(f"{str(mp)!r}: view 'agent'; allowed: 'slot' or 'game'")
    return meta


def load_sb3_policy(
    path: str | os.PathLike,
    config: RelayConfig | None = None,
    deterministic: bool = True,
    seed: int | None = 0,
    device: str = "cpu",
) -> SB3Policy:
    """Load the SB3 model at ``path`` and its metadata; return it as a BatchPolicy for ``config``.

    ``config`` None plays the game the model was trained on
    (:func:`relay_gym.models.envelope.trained_config`). A config of
    another K or scenario is refused (``ValueError`` naming both). ``seed`` drives the sampling
    of stochastic actions (``deterministic=False``) only.
    """
    from relay_gym.models.zoo import is_zoo_run_folder, load_zoo_policy

    zip_path = model_path(path)
    if not meta_path(zip_path).exists() and is_zoo_run_folder(zip_path.parent):
        # an rl-zoo3 run folder, or its model file (relay-eval passes the resolved file)
        folder = zip_path.parent
        return load_zoo_policy(folder, config, deterministic=deterministic, seed=seed,
                               device=device)  # fmt: skip
    zip_path, meta, config = format_named("sb3 model").open(zip_path, config, "SB3 model")
    name = f"model {str(zip_path)!r}"
    model = sb3_algorithm_class(meta["algorithm"]).load(str(zip_path), device=device)
    cls = RecurrentSB3Policy if meta["algorithm"] == "RecurrentPPO" else SB3Policy
    return cls(model, meta, config, deterministic=deterministic, seed=seed, name=name)


def load_policy(path: str | os.PathLike, config: RelayConfig | None = None,
                deterministic: bool = True, seed: int | None = 0) -> SB3Policy:  # fmt: skip
    """The format registry's loader (:func:`load_sb3_policy` on the CPU)."""
    return load_sb3_policy(path, config, deterministic=deterministic, seed=seed)
