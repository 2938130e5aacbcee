"""What a learner sees and does: one frozen description of an observation layout and action format.

Every place that builds observations for a learner (the SB3 VecEnvs, the PettingZoo view, the
harness's model policies, the model metadata and the training code) describes them with one
:class:`ObservationSpec` and asks it for sizes, entry names, spaces and the batch itself, so the
layout is written once, in :mod:`relay_gym.core.observations`.

Views:

* ``"slot"``: one row per drone, for one policy shared by every drone (SB3's slot VecEnv). A row
  is the drone's ``observation`` ("local", "maddpg", "global" or "set"), followed by its game's
  global state when ``with_global_state`` (the centralized-critic input); the action is one
  drone's.
* ``"agent"``: the same rows, one per PettingZoo / TorchRL agent; the global state is given
  separately (``state``), so ``with_global_state`` is False.
* ``"game"``: one row per game, the global state, and the joint action of all K drones
  (the centralized env); ``observation`` is then "global".

The ``"set"`` observation (team-size invariant) travels through the slot and agent views as one
flat row per drone, own features first, then the other drones' entity blocks
(:mod:`relay_gym.core.observations`); :meth:`ObservationSpec.set_dims` gives the split
(own_dim, entity_dim), which does not depend on K, and :meth:`ObservationSpec.observe_set` the
two arrays without the flattening.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from relay_gym.core.actions import check_action_type, drone_action_space, joint_action_space
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observations import (
    SET_KIND,
    check_observation_kind,
    drone_observations,
    global_state,
    global_state_size,
    observation_names,
    observation_size,
    set_entity_size,
    set_observations,
    set_own_size,
)

VIEWS = ("slot", "agent", "game")


@dataclass(frozen=True)
class ObservationSpec:
    """An observation layout and action format (module docstring); validated on construction."""

    view: str = "slot"
    """"slot" (shared per-drone policy), "agent" (one agent per drone) or "game" (centralized)."""
    observation: str = "local"
    """The drone's own part: "local" (the paper's MAPPO), "maddpg", "global" or "set" (own
    features, then the other drones as entities: team-size invariant)."""
    with_global_state: bool = False
    """Slot view only: append the game's global state to every drone's row."""
    action_type: str = "continuous"
    """"continuous" (Box in [-1, 1]) or "discrete" (SPEC.md, "Actions")."""

    def __post_init__(self) -> None:
        if self.view not in VIEWS:
            raise ValueError(f"view: got {self.view!r}; allowed: {', '.join(map(repr, VIEWS))}")
        check_observation_kind(self.observation)
        check_action_type(self.action_type)
        if not isinstance(self.with_global_state, bool):
            raise ValueError(
                f"with_global_state: got {self.with_global_state!r}; allowed: True or False"
            )
        if self.view == "game" and (self.observation != "global" or self.with_global_state):
            raise ValueError(
                "view 'game' observes the global state: observation must be 'global' and "
                f"with_global_state False (got {self.observation!r}, {self.with_global_state!r})"
            )
        if self.view == "agent" and self.with_global_state:
            raise ValueError(
                "view 'agent' gives the global state separately (state()); "
                "with_global_state must be False"
            )

    @classmethod
    def game(cls, action_type: str = "continuous") -> ObservationSpec:
        """The centralized view: global state in, joint action out."""
        return cls("game", "global", False, action_type)

    # ------------------------------------------------------------------ sizes and names
    def agent_size(self, config: RelayConfig) -> int:
        """Length of the drone's own part of a row (the actor's input); G in the game view."""
        return observation_size(config, self.observation)

    def size(self, config: RelayConfig) -> int:
        """Length of one row: own part, plus the global state when ``with_global_state``."""
        extra = global_state_size(config) if self.with_global_state else 0
        return self.agent_size(config) + extra

    def names(self, config: RelayConfig, agent: int = 0) -> list[str]:
        """The name of every entry of drone ``agent``'s row (global part prefixed ``global.``)."""
        names = observation_names(config, self.observation, agent)
        if self.with_global_state:
            names = names + [f"global.{s}" for s in observation_names(config, "global")]
        return names

    # ------------------------------------------------------------------ spaces
    def observation_space(self, config: RelayConfig) -> spaces.Box:
        """One row's space: ``Box(-inf, inf, (size,), float32)``."""
        return spaces.Box(-np.inf, np.inf, (self.size(config),), dtype=np.float32)

    def action_space(self, config: RelayConfig) -> spaces.Space:
        """One drone's action space (slot, agent) or the joint action space (game)."""
        if self.view == "game":
            return joint_action_space(config, self.action_type)
        return drone_action_space(config, self.action_type)

    # ------------------------------------------------------------------ the batch
    def observe(self, engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
        """float32 rows for the games at ``index`` (all if None): (m, K, size) per drone in the
        slot and agent views, (m, G) in the game view."""
        if self.view == "game":
            return global_state(engine, index)
        return drone_observations(engine, self.observation, self.with_global_state, index)

    @property
    def team_size_invariant(self) -> bool:
        """Whether the drone's own part is the set observation (sizes of its parts do not
        depend on K) and no K-shaped global state is appended."""
        return self.observation == SET_KIND and not self.with_global_state

    def set_dims(self, config: RelayConfig) -> tuple[int, int]:
        """(own_dim, entity_dim) of the set observation; ``ValueError`` for another kind."""
        if self.observation != SET_KIND:
            raise ValueError(f"set_dims: observation is {self.observation!r}, not 'set'")
        return set_own_size(config), set_entity_size(config)

    def observe_set(
        self, engine: RelayEngine, index: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(own (m, K, own_dim), entities (m, K, K - 1, entity_dim)) for the set kind."""
        self.set_dims(engine.config)
        return set_observations(engine, index)

    # ------------------------------------------------------------------ metadata
    def as_dict(self) -> dict[str, Any]:
        """The four fields, as saved in model metadata."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ObservationSpec:
        """The spec saved by :meth:`as_dict` (other keys of ``data`` are ignored)."""
        return cls(
            view=data["view"],
            observation=data["observation"],
            with_global_state=data["with_global_state"],
            action_type=data["action_type"],
        )
