"""The budget derived from the project's own baseline (SPEC.md, "Budget").

budget(R; K) = gamma^{-T#} sum_{t < T#} gamma^t sum_k |dp_{k,t}|^2 of the baseline *executed in
the engine* from the dimensioning state x# (every drone at (1.1 R, 0)) in the isotropic,
jammer-free game with C_time = 1.5, T# its delivery time; smoothed by a quadratic least-squares
fit a R^2 + b R + c over ``GRID_POINTS`` equally spaced R in [K, K + 4] R_com, clipped at 0
(a budget is never negative; the fit dips below 0 only near R = R_com for K = 1).

The samples are taken with the game's own R_com, sigma_p, gamma and SINR_0 (the fields that
change the baseline's motion); the run uses c_pos = 1 and c_phi = 0 so that the engine's
discounted cost is exactly the discounted accumulated squared motion, and budget = "none", so
that the engine needs no budget to be played. Coefficients are cached in memory and on disk
(``~/.cache/relay_gym/derived_budget.json``, keyed by those parameters; set the environment
variable ``RELAY_GYM_NO_DISK_CACHE=1`` to skip the disk). One fit takes well under a second.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import time
from pathlib import Path

import numpy as np

from relay_gym.core.budget import budget_values
from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import dimensioning_states

#: R samples per K in [K, K + 4] R_com.
GRID_POINTS = 41
_CACHE_VERSION = 2  # bump whenever the baseline's motion changes (it defines the samples)
_memory: dict[tuple, tuple[float, float, float]] = {}
_log = logging.getLogger("relay_gym")


def dimensioning_config(config: RelayConfig) -> RelayConfig:
    """The config of the dimensioning runs: isotropic, no jammer, no budget, C_time = 1.5,
    no noise, c_pos = 1, c_phi = 0 (all other fields of ``config`` kept)."""
    return dataclasses.replace(
        config,
        directional=False,
        jammer=False,
        budget="none",
        budget_coefficients=None,
        horizon_factor=1.5,
        noise_pos=0.0,
        noise_phi=0.0,
        c_pos=1.0,
        c_phi=0.0,
    )


def _key(config: RelayConfig) -> tuple:
    return (
        _CACHE_VERSION,
        config.n_agents,
        float(config.r_com),
        float(config.sigma_p),
        float(config.gamma),
        float(config.sinr_threshold),
        GRID_POINTS,
    )


def dimensioning_samples(config: RelayConfig, R: np.ndarray) -> np.ndarray:
    """Unsmoothed budget samples: the executed baseline's discounted squared motion from x#,
    divided by gamma^{T#}, for every R given (R_com). Raises if x# is not delivered."""
    from relay_gym.baseline.policy import BaselinePolicy
    from relay_gym.core.rollout import rollout

    cfg = dimensioning_config(config)
    R = np.atleast_1d(np.asarray(R, dtype=np.float64))
    metrics = rollout(BaselinePolicy(cfg), cfg, dimensioning_states(cfg, R))
    if not metrics["success"].all():
        bad = R[~metrics["success"]]
        raise RuntimeError(f"derived budget: the baseline does not deliver x# at R = {bad}")
    # V = gamma^T * 0 - sum_t gamma^t |dp_t|^2 (budget 'none', c_pos = 1, c_phi = 0)
    disc_motion = -metrics["V"]
    return disc_motion / cfg.gamma ** metrics["T_del"].astype(np.float64)


def derived_budget_coefficients(config: RelayConfig) -> tuple[float, float, float]:
    """(a, b, c) of the derived budget a R^2 + b R + c for ``config`` (cached)."""
    key = _key(config)
    if key in _memory:
        return _memory[key]
    coef = _disk_get(key)
    if coef is None:
        K, rc = config.n_agents, config.r_com
        R = np.linspace(K * rc, (K + 4) * rc, GRID_POINTS)
        a, b, c = np.polyfit(R, dimensioning_samples(config, R), 2)
        coef = (float(a), float(b), float(c))
        _disk_put(key, coef)
    _memory[key] = coef
    return coef


def resolve_budget(config: RelayConfig) -> RelayConfig:
    """``config`` with ``budget="derived"`` resolved into its coefficients (the same config when
    it needs none or has them). Computing a fit plays the baseline from x# (well under a second;
    cached) and says so on the ``relay_gym`` logger."""
    if config.budget != "derived" or config.budget_coefficients is not None:
        return config
    cached = _key(config) in _memory
    t0 = time.perf_counter()
    coef = derived_budget_coefficients(config)
    if not cached:
        _log.info(
            "budget='derived' for K=%d resolved in %.2f s: a, b, c = %.6g, %.6g, %.6g",
            config.n_agents, time.perf_counter() - t0, *coef,
        )  # fmt: skip
    return dataclasses.replace(config, budget_coefficients=coef)


def derived_budget(config: RelayConfig, R: np.ndarray) -> np.ndarray:
    """budget(R; K) derived from the baseline, shape of R (the fit clipped at 0: it can dip just
    below 0 near R = R_com for K = 1, where the true budget is about 0)."""
    return budget_values(resolve_budget(dataclasses.replace(config, budget="derived")), R)


def _cache_file() -> Path | None:
    if os.environ.get("RELAY_GYM_NO_DISK_CACHE"):
        return None
    return Path.home() / ".cache" / "relay_gym" / "derived_budget.json"


def _disk_get(key: tuple) -> tuple[float, float, float] | None:
    path = _cache_file()
    if path is None or not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
        value = data.get(json.dumps(key))
    except (OSError, ValueError):
        return None
    if not (isinstance(value, list) and len(value) == 3):
        return None
    return (float(value[0]), float(value[1]), float(value[2]))


def _disk_put(key: tuple, coef: tuple[float, float, float]) -> None:
    path = _cache_file()
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        data = json.loads(path.read_text()) if path.exists() else {}
        data[json.dumps(key)] = list(coef)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
        tmp.replace(path)
    except (OSError, ValueError):
        pass
