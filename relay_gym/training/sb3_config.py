"""The SB3 side of relay-train's settings: the SB3 class of each algorithm (its record in
:mod:`relay_gym.training.algorithms`) and the keyword arguments of its constructor from
``hyperparams``, checked against the class's signature (``lin_`` schedules, rl-zoo3's
exploration-noise keys, the set features extractor's keys)."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.training.algorithms import algorithm_record, algorithm_records
from relay_gym.training.settings import RunSettings

#: Hyperparameters that may be given as ``"lin_<start>"`` (rl-zoo3's notation): a value falling
#: linearly from ``start`` to 0 over the training (SB3's ``LinearSchedule``).
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
#: rl-zoo3's exploration-noise keys of the off-policy learners: ``noise_type`` (one of
#: :data:`NOISE_TYPES`) and ``noise_std`` (the noise's standard deviation per action component,
#: in the action units of SPEC.md, "Actions": [-1, 1]); they become SB3's ``action_noise``.
NOISE_KEYS = ("noise_type", "noise_std")
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def sb3_class(algo: str) -> Any:
    """The SB3 class of a relay-train algorithm name (its record's library class)."""
    return algorithm_record(algo).library_class_object()


def linear_schedule_of(name: str, value: Any) -> Any:
    """``value``, or SB3's ``LinearSchedule(start, 0, 1)`` for ``"lin_<start>"`` in a scheduled
    hyperparameter; ``ValueError`` for a malformed one."""
    if not (isinstance(value, str) and value.startswith("lin_")):
        return value
    if name not in SCHEDULED:
        raise ValueError(f"hyperparams.{name}: {value!r}; lin_ schedules only for {SCHEDULED}")
    try:
        start = float(value[4:])
    except ValueError:
        raise ValueError(f"hyperparams.{name}: got {value!r}; expected lin_<number>") from None
    from stable_baselines3.common.utils import LinearSchedule

    return LinearSchedule(start, 0.0, 1.0)


def sb3_hyperparams(settings: RunSettings) -> dict[str, Any]:
    """The keyword arguments of the SB3 class for ``settings.hyperparams``, checked against the
    class's signature: unknown names, a string where the class's default is a number, a
    malformed ``lin_`` schedule are ``ValueError``; an integral float for an integer parameter
    is made an int. ``policy_kwargs`` stays a mapping."""
    cls = sb3_class(settings.algo)
    params = inspect.signature(cls.__init__).parameters
    set_here = ("self", "policy", "env", "seed", "device", "verbose", "tensorboard_log",
                "_init_setup_model")  # fmt: skip
    allowed = sorted(n for n in params if n not in set_here)
    out: dict[str, Any] = {}
    hyperparams = settings.hyperparams_copy()
    noise = {k: hyperparams.pop(k) for k in NOISE_KEYS if k in hyperparams}
    if noise:
        out["action_noise"] = _noise_spec(settings.algo, noise)
    for name, value in hyperparams.items():
        if name == "action_noise":
            raise ValueError(
                "hyperparams.action_noise: give hyperparams.noise_type and "
                "hyperparams.noise_std instead (rl-zoo3's keys)"
            )
        if name not in allowed:
            raise ValueError(
                f"hyperparams.{name}: not an argument of SB3's {cls.__name__} (hyperparams for "
                f"{cls.__name__}: allowed: {', '.join(allowed)})"
            )
        default = params[name].default
        numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
        if name in SCHEDULED and isinstance(value, str):
            out[name] = linear_schedule_of(name, value)
            continue
        if numeric and (isinstance(value, (str, bool)) or value is None):
            raise ValueError(
                f"hyperparams.{name}: got {value!r}; expected a number (SB3's {cls.__name__} "
                f"default is {default!r})"
            )
        if isinstance(default, int) and not isinstance(default, bool) and isinstance(value, float):
            if not value.is_integer():
                raise ValueError(f"hyperparams.{name}: got {value!r}; expected an integer")
            value = int(value)
        if name == "policy_kwargs" and value is not None and not isinstance(value, dict):
            raise ValueError(f"hyperparams.policy_kwargs: got {value!r}; expected a mapping")
        out[name] = value
    return out


def _noise_spec(algo: str, noise: dict[str, Any]) -> tuple[str, float]:
    """(type, std) of rl-zoo3's ``noise_type`` / ``noise_std``; ``ValueError`` when they are
    incomplete, malformed, or given to an algorithm without exploration noise."""
    if algorithm_record(algo).on_policy:
        raise ValueError(
            f"hyperparams.noise_type / noise_std: only for {sb3_algorithms(False)}, not {algo}"
        )
    kind, std = noise.get("noise_type"), noise.get("noise_std")
    if kind not in NOISE_TYPES:
        raise ValueError(
            f"hyperparams.noise_type: got {kind!r}; allowed: {', '.join(NOISE_TYPES)} "
            "(with hyperparams.noise_std)"
        )
    if isinstance(std, bool) or not isinstance(std, (int, float)) or not std > 0:
        raise ValueError(f"hyperparams.noise_std: got {std!r}; expected a number > 0")
    return str(kind), float(std)


def sb3_algorithms(on_policy: bool) -> str:
    """The SB3 algorithms of the registry that are on-policy (or off-policy), for a message:
    ``"ppo and a2c"``, ``"a, b and c"``."""
    names = [r.name for r in algorithm_records() if r.framework == "sb3"
             and r.on_policy == on_policy]  # fmt: skip
    return " and ".join(names) if len(names) < 3 else ", ".join(names[:-1]) + " and " + names[-1]


def action_noise_of(spec: tuple[str, float], action_dim: int) -> Any:
    """SB3's action noise for ``(type, std)``: zero-mean, ``std`` in every action component."""
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kind, std = spec
    cls = NormalActionNoise if kind == "normal" else OrnsteinUhlenbeckActionNoise
    return cls(mean=np.zeros(action_dim), sigma=np.full(action_dim, std))


def set_extractor_kwargs(policy_kwargs: dict[str, Any], config: RelayConfig) -> dict[str, Any]:
    """``policy_kwargs`` with the set features extractor
    (:class:`~relay_gym.training.set_sb3.SetFeaturesExtractor`) for ``config``'s scenario; the
    given ``features_extractor_kwargs`` (``hidden``, ``embed``, ``nearest``) override its
    defaults. ``ValueError`` for another extractor class or an unknown extractor key."""
    from relay_gym.training.set_sb3 import SetFeaturesExtractor, set_policy_kwargs

    if policy_kwargs.get("features_extractor_class", SetFeaturesExtractor) is not (
        SetFeaturesExtractor
    ):
        raise ValueError("hyperparams.policy_kwargs.features_extractor_class: observation 'set' "
                         "uses the set features extractor")  # fmt: skip
    given = dict(policy_kwargs.get("features_extractor_kwargs") or {})
    fixed = ("self", "observation_space", "jammer", "directional")  # from the space and config
    allowed = [n for n in inspect.signature(SetFeaturesExtractor.__init__).parameters
               if n not in fixed]  # fmt: skip
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        raise ValueError(f"hyperparams.policy_kwargs.features_extractor_kwargs: unknown keys "
                         f"{unknown}; allowed: {', '.join(allowed)}")  # fmt: skip
    out = {**policy_kwargs, **set_policy_kwargs(config)}
    out["features_extractor_kwargs"] = {**out["features_extractor_kwargs"], **given}
    return out
