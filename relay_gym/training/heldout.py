"""Periodic evaluation during training, on held-out states, through the harness's own code.

The states are ``relay_gym.evaluation.states.sample_states(config, n, [seed, K, 0])`` with the
held-out seed of the run (default :data:`relay_gym.training.setting_values.HELDOUT_SEED`, not the
evaluation sets' ``EVAL_BASE_SEED``), played at the evaluation horizon C_time = 1.5 with
:func:`relay_gym.core.rollout.rollout` (what the harness's chunks use), deterministic actions, no
fallback. The baseline is played once on the same states, so ``V_over_baseline`` is paired:
mean V of the policy / mean V of the baseline on the same states. Any framework passes a
:class:`~relay_gym.core.policy.BatchPolicy`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import BatchPolicy
from relay_gym.core.rollout import rollout
from relay_gym.evaluation.policies import make_policy
from relay_gym.evaluation.states import sample_states

#: C_time of the evaluation (SPEC.md, "Training aids").
EVAL_HORIZON_FACTOR = 1.5


class HeldoutEvaluation:
    """The held-out states of a run and the baseline's metrics on them.

    Args:
        config: the training game (its horizon factor is replaced by 1.5).
        n_states: number of held-out states (> 0).
        seed: the held-out seed.
    """

    def __init__(self, config: RelayConfig, n_states: int, seed: int) -> None:
        self.config = dataclasses.replace(config, horizon_factor=EVAL_HORIZON_FACTOR)
        self.states = sample_states(self.config, n_states, [int(seed), config.n_agents, 0])
        base = rollout(make_policy("baseline", self.config, 0), self.config, self.states)
        self.baseline_V = float(np.mean(base["V"]))

    def evaluate(self, policy: BatchPolicy) -> dict[str, float]:
        """``success_rate``, ``V_mean``, ``V_over_baseline``, ``T_del_mean``, ``D_tot_mean``."""
        m = rollout(policy, self.config, self.states)
        v = float(np.mean(m["V"]))
        return {
            "success_rate": float(np.mean(m["success"])),
            "V_mean": v,
            "V_over_baseline": v / self.baseline_V if self.baseline_V != 0 else float("nan"),
            "T_del_mean": float(np.mean(m["T_del"])),
            "D_tot_mean": float(np.mean(m["D_tot"])),
        }

    def actor_scalars(self, policy: BatchPolicy) -> dict[str, float]:
        """The actor's entropy, P(stay) and state dependence on the held-out initial states
        (:mod:`relay_gym.training.actor_diagnostics`; empty for the centralized game view)."""
        from relay_gym.training.actor_diagnostics import policy_diagnostics

        return policy_diagnostics(policy, self.config, self.states)
