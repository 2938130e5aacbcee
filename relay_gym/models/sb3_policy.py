"""A loaded SB3 model playing batches of games: :class:`SB3Policy` (feed-forward models) and
:class:`RecurrentSB3Policy` (sb3-contrib's RecurrentPPO, its LSTM state carried through each
episode), and the K / scenario check of a model's metadata against a game.

:mod:`relay_gym.models.sb3` (metadata, files, ``load_sb3_policy``) and
:mod:`relay_gym.models.zoo` (rl-zoo3 run folders) both build on this module, which
imports neither.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from relay_gym.core.actions import blank_actions
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observation_spec import ObservationSpec


def check_compatible(meta: dict[str, Any], config: RelayConfig, name: str = "model") -> None:
    """``ValueError`` unless ``config`` has the model's scenario, and its K unless the model
    is team-size invariant (:mod:`relay_gym.models.sb3`, "K and scenario")."""
    if config.n_agents != meta["n_agents"] and not meta.get("team_size_invariant", False):
        raise ValueError(
            f"{name}: trained for K={meta['n_agents']}, requested K={config.n_agents}; its "
            f"{meta['view']} view with observation {meta['observation']!r} has a size fixed by K, "
            "so it cannot play another K"
        )
    if config.scenario != meta["scenario"]:
        raise ValueError(
            f"{name}: trained on scenario {meta['scenario']!r}, requested {config.scenario!r}; "
            "the observation's jammer and antenna fields depend on the scenario"
        )


def widen_observation_space(model: Any, space: Any) -> None:
    """Give a team-size-invariant ``model`` (and its policy) the observation space ``space`` of
    the K it is to play: SB3's ``predict`` checks observations against it, while the set
    features extractor reads rows of any K. ``model`` is changed in place."""
    model.observation_space = space
    model.policy.observation_space = space


class SB3Policy:
    """A loaded SB3 model playing batches of games (a :class:`relay_gym.core.policy.BatchPolicy`).

    Attributes: ``model`` (the SB3 model), ``meta`` (its metadata), ``config``, ``action_type``,
    ``deterministic``.
    """

    def __init__(
        self,
        model: Any,
        meta: dict[str, Any],
        config: RelayConfig,
        deterministic: bool = True,
        seed: int | None = 0,
        name: str = "model",
    ) -> None:
        check_compatible(meta, config, name)
        self.model = model
        self.meta = meta
        self.config = config
        #: The observation layout and action format the model was trained on.
        self.spec = ObservationSpec.from_dict(meta)
        self.view = self.spec.view
        self.action_type = self.spec.action_type
        self.deterministic = bool(deterministic)
        self._rng = np.random.default_rng(seed)
        dim = self.spec.size(config)
        if meta.get("team_size_invariant", False) and config.n_agents != meta["n_agents"]:
            widen_observation_space(model, self.spec.observation_space(config))
        if tuple(model.observation_space.shape) != (dim,):
            raise ValueError(
                f"model: observes shape {tuple(model.observation_space.shape)}, but its metadata "
                f"describes ({dim},)"
            )

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Nothing to do: the models are memoryless (feed-forward) policies."""

    def observations(self, engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
        """The model's input for the games at ``index``: (m * K, D) in the slot view (rows
        ``g * K + k``), (m, G) in the game view; float32."""
        obs = self.spec.observe(engine, index)  # (m, G) or (m, K, D [+ G])
        return obs.reshape(-1, obs.shape[-1])

    def _predict(self, obs: np.ndarray) -> np.ndarray:
        if self.deterministic:
            actions, _ = self.model.predict(obs, deterministic=True)
            return actions
        import torch

        step_seed = int(self._rng.integers(0, 2**63 - 1))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(step_seed)
            actions, _ = self.model.predict(obs, deterministic=False)
        return actions

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """Joint actions (n, K, action_dim) or (n, K) for every game; ended games get zeros."""
        n = engine.n_envs
        active = np.flatnonzero(engine.active)
        out = blank_actions(self.config, self.action_type, n)
        if active.shape[0] == 0:
            return out
        actions = np.asarray(self._predict(self.observations(engine, active)))
        out[active] = actions.reshape((active.shape[0],) + out.shape[1:])
        return out


class RecurrentSB3Policy(SB3Policy):
    """An sb3-contrib ``RecurrentPPO`` model: its LSTM state is carried from step to step of
    each episode, one state per slot (drone of a game in the slot view, game in the game
    view), and restarted at each game's reset."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._state: tuple[np.ndarray, np.ndarray] | None = None
        self._start = np.zeros(0, dtype=bool)
        self._spg = self.config.n_agents if self.view == "slot" else 1

    def _rows(self, games: np.ndarray) -> np.ndarray:
        return (np.asarray(games)[:, None] * self._spg + np.arange(self._spg)).reshape(-1)

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Zero the LSTM state of the games at ``index`` and mark their next step a start."""
        rows = engine.n_envs * self._spg
        if self._state is None or self._state[0].shape[1] != rows:
            shape = self.model.policy.lstm_hidden_state_shape  # (layers, 1, hidden)
            zeros = np.zeros((shape[0], rows, shape[2]), dtype=np.float32)
            self._state = (zeros, zeros.copy())
            self._start = np.ones(rows, dtype=bool)
        r = self._rows(np.arange(engine.n_envs)[index])
        self._state[0][:, r] = 0.0
        self._state[1][:, r] = 0.0
        self._start[r] = True

    def _predict_rows(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        assert self._state is not None
        state = (self._state[0][:, rows], self._state[1][:, rows])
        kwargs = {"state": state, "episode_start": self._start[rows]}
        if self.deterministic:
            actions, new = self.model.predict(obs, deterministic=True, **kwargs)
        else:
            import torch

            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(int(self._rng.integers(0, 2**63 - 1)))
                actions, new = self.model.predict(obs, deterministic=False, **kwargs)
        self._state[0][:, rows], self._state[1][:, rows] = new[0], new[1]
        self._start[rows] = False
        return actions

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """Joint actions as :meth:`SB3Policy.act_batch`, with the LSTM state carried."""
        n = engine.n_envs
        if self._state is None:
            self.reset_batch(engine, np.arange(n))
        active = np.flatnonzero(engine.active)
        out = blank_actions(self.config, self.action_type, n)
        if active.shape[0] == 0:
            return out
        obs = self.observations(engine, active)
        actions = np.asarray(self._predict_rows(obs, self._rows(active)))
        out[active] = actions.reshape((active.shape[0],) + out.shape[1:])
        return out


def sb3_algorithm_class(name: str) -> Any:
    import stable_baselines3

    if hasattr(stable_baselines3, name):
        return getattr(stable_baselines3, name)
    try:
        import sb3_contrib
    except ImportError:
        raise ValueError(
            f"SB3 model: algorithm {name!r} is from sb3-contrib, which is not installed "
            "(pip install sb3-contrib)"
        ) from None
    return getattr(sb3_contrib, name)
