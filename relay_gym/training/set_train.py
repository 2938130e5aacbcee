"""``relay-train --algo set-mappo``: one team-size-invariant policy trained across several K, in
stages cycling K, with the PPO update of :mod:`relay_gym.training.set_ppo`.

Stages: stage s trains at K = ``stage_agents[s % len(stage_agents)]`` (with ``stage_grow`` G > 0,
over the first ``1 + s // G`` of them: :func:`stage_agent`) for ``stage_steps`` game
steps (one step of one game, all K drones), rounded up to whole iterations of ``n_games *
n_steps`` game steps, until ``--steps`` game steps in all. The actor, the critic and their Adam
state are the same modules in every stage (their weights do not depend on K); each stage builds
its own batch of ``n_games`` games of its K (:class:`relay_gym.training.aids.AidedEngine`: the
training aids, driven by the overall progress = game steps done / ``--steps``); game g of K's
batch goes on counting its episodes from K's last stage (the aids' episode windows), and the
checkpoints keep those counts.

Settings: relay-train's (scenario, steps, seed, n_games, horizon_factor, aids, action_type,
warm_start, eval, checkpoint_every, device) and the keys of ``hyperparams``, the fields of
:class:`~relay_gym.training.algorithms.SetMappoHyperparams` over :data:`SET_DEFAULTS`
(``stage_agents``, default ``[agents]``; ``eval_agents``: K evaluated
besides the trained ones, zero-shot; ``best_min_success``: the best model is the best mean
V / baseline V over the trained K among the evaluations at which every trained K reached this
success rate, while none has among all; the network sizes and the PPO settings).

The run lifecycle (:mod:`relay_gym.training.lifecycle`) drives a :class:`SetAdapter`: held-out
evaluations at every trained K and ``eval_agents`` (TensorBoard ``K_<k>/eval/*``, and
``eval/*`` the summary over the trained K), checkpoints ``checkpoints/checkpoint_<N>.pt``
(actor, critic and optimizer state, stage, steps done in it, game steps per K, torch's
generator: one written in the middle of a stage resumes it exactly, its games from new states)
beside the actor ``checkpoints/step_<N>.set.pt``, and ``best_model.set.pt`` /
``final_model.set.pt``. Per-K TensorBoard scalars are ``K_<k>/rollout/*`` and
``K_<k>/train/*``; ``train/stage_K`` marks the stage ends. ``status.json`` adds ``stage``
(stages done) and ``frames_per_k`` (game steps trained per K).

Warm start: before the first stage the actor and critic imitate the expert on its episodes at
every stage K (one group of rows per K, the critic's targets divided by the stage's reward
scale); a continuous actor's log standard deviation is then set to ``warm_start.log_std``. The
discrete actions nearest to the planner's deliver in 15.5 % of iso K = 3 states
(docs/probes.md, S1), so a discrete set actor cannot imitate it; a continuous one can.
"""

from __future__ import annotations

import copy
import dataclasses
import sys
from collections import deque
from pathlib import Path
from typing import Any

import torch

from relay_gym.core.config import RelayConfig
from relay_gym.models.networks import SetActor, SetArch, SetCritic, observe
from relay_gym.models.set_model import SetModelPolicy, save_set_model
from relay_gym.training.algorithms import SetMappoHyperparams
from relay_gym.training.run import RunFolder, partial_path
from relay_gym.training.set_ppo import PPOSettings, Stage, ppo_iteration, reward_scale
from relay_gym.training.settings import RunSettings

#: The set trainer's values of the ``hyperparams`` not given (:class:`SetMappoHyperparams`'s
#: None); the PPO ones are :class:`~relay_gym.training.set_ppo.PPOSettings`'.
SET_DEFAULTS: dict[str, Any] = {
    "stage_agents": [], "stage_steps": 50_000, "stage_grow": 0, "eval_agents": [],
    "best_min_success": 0.98,
    "hidden": 64, "embed": 64, "lr": 3e-4, **dataclasses.asdict(PPOSettings()),
}  # fmt: skip


def stage_agent(agents: list[int], stage: int, grow: int = 0) -> int:
    """The K of stage ``stage`` (0-based): ``agents`` in turn; with ``grow`` > 0 a curriculum
    over team size, the turn taken over the first ``1 + stage // grow`` of them only (the
    first K alone for ``grow`` stages, then the first two, ...)."""
    n = len(agents) if grow <= 0 else min(len(agents), 1 + stage // grow)
    return agents[stage % n]


def set_hyperparams(settings: RunSettings) -> SetMappoHyperparams:
    """The ``hyperparams`` of a set-mappo run, over :data:`SET_DEFAULTS` (the registry's check:
    ``ValueError`` naming a bad or unknown key), and more minibatches than game steps per
    iteration refused."""
    hp = SetMappoHyperparams.filled(settings.hyperparams, SET_DEFAULTS)
    if settings.n_games * hp.n_steps < hp.minibatches:
        raise ValueError("hyperparams.minibatches: more minibatches than game steps per "
                         "iteration (n_games * n_steps)")  # fmt: skip
    return hp


def ppo_settings(hp: SetMappoHyperparams) -> PPOSettings:
    """The PPO update's settings of ``hp``."""
    return PPOSettings(**{f.name: getattr(hp, f.name) for f in dataclasses.fields(PPOSettings)})


class SetAdapter:
    """The set trainer in the run lifecycle
    (:class:`relay_gym.training.lifecycle.TrainerAdapter`)."""

    model_suffix = ".set.pt"

    def __init__(self, settings: RunSettings) -> None:
        from relay_gym.training.lifecycle import run_device

        self.settings = settings
        self.hp = hp = set_hyperparams(settings)
        self.ppo = ppo_settings(hp)
        self.agents = list(hp.stage_agents) or [int(settings.agents)]
        self.device = run_device(settings)
        cfg1 = RelayConfig.for_scenario(settings.scenario, n_agents=1)
        arch = SetArch(cfg1.jammer, cfg1.directional, hp.hidden, hp.embed, settings.action_type)
        torch.manual_seed(settings.seed)
        self.actor = SetActor(arch).to(self.device)
        self.critic = SetCritic(arch).to(self.device)
        params = list(self.actor.parameters()) + list(self.critic.parameters())
        self.optim = torch.optim.Adam(params, lr=hp.lr, eps=1e-5)
        self.steps = 0
        self.stage = 0
        self.stage_done = 0
        self.frames_per_k: dict[int, int] = {}
        self._recent: dict[int, deque] = {}
        #: Finished episodes of each game of K's batch at its last stage's end (or checkpoint).
        self.episodes: dict[int, Any] = {}
        self._stage: Stage | None = None

    def config(self, K: int) -> RelayConfig:
        """The training game at K drones (the run's scenario and C_time)."""
        s = self.settings
        return RelayConfig.for_scenario(s.scenario, n_agents=K, horizon_factor=s.horizon_factor)

    # ------------------------------------------------------------------ state
    def state_files(self, run: RunFolder) -> list[tuple[int, Path]]:
        return run.checkpoint_files("checkpoint", ".pt")

    def load_state(self, path: Path) -> int:
        data = torch.load(path, map_location=self.device, weights_only=True)
        self.actor.load_state_dict(data["actor"])
        self.critic.load_state_dict(data["critic"])
        self.optim.load_state_dict(data["optim"])
        self.steps, self.stage = int(data["game_steps"]), int(data["stage"])
        self.stage_done = int(data["stage_done"])
        self.frames_per_k = {int(k): int(v) for k, v in data["frames_per_k"].items()}
        torch.set_rng_state(data["torch_rng"].cpu())
        return self.steps

    def save_state(self, run: RunFolder, game_steps: int, extra: dict[str, Any]) -> None:
        """``checkpoint_<N>.pt`` (module docstring) and the actor ``step_<N>.set.pt``."""
        path = run.checkpoints / f"checkpoint_{int(game_steps):012d}.pt"
        data = {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "optim": self.optim.state_dict(), "game_steps": int(game_steps),
                "stage": self.stage, "stage_done": self.stage_done,
                "frames_per_k": self.frames_per_k, "torch_rng": torch.get_rng_state()}  # fmt: skip
        tmp = partial_path(path)
        try:
            torch.save(data, tmp)
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        self.export(run.checkpoint_path(game_steps, self.model_suffix), extra)

    def aid_episodes(self) -> dict[str, Any]:
        """The games' finished episodes per K (``K<k>``; the stage's games now)."""
        live = {} if self._stage is None else {self._stage.K: self._stage.engine.episodes_done()}
        return {f"K{k}": v for k, v in sorted({**self.episodes, **live}.items())}

    def resume_aid_episodes(self, counts: dict[str, Any]) -> None:
        """Continue them (each K's next stage starts from its counts)."""
        for key, value in counts.items():
            if not (key.startswith("K") and key[1:].isdigit()):
                raise ValueError(f"resume: episode counts of {key!r}; expected K<k> keys")
            self.episodes[int(key[1:])] = value

    def build(self, lifecycle: Any) -> None:
        pass  # the modules are made in __init__; each stage makes its games

    def iteration_steps(self) -> int:
        return self.settings.n_games * self.ppo.n_steps

    def game_steps(self) -> int:
        return self.steps

    def status_extra(self) -> dict[str, Any]:
        frames = {str(k): int(v) for k, v in sorted(self.frames_per_k.items())}
        return {"stage": int(self.stage), "frames_per_k": frames}

    # ------------------------------------------------------------------ warm start
    def warm_start(self, ws: Any, seed: int) -> tuple[int, list[dict[str, float]]]:
        """Fit the actor and critic to the expert's (game, step) rows of every stage K."""
        from relay_gym.training.warm_start import demonstrations, fit

        actor, critic = self.actor, self.critic
        groups = []
        for K in sorted(set(self.agents)):
            cfg = self.config(K)
            groups.append(demonstrations(
                cfg, ws.n_states, seed, ws.expert,
                lambda e, a: dict(zip(("own", "ents"), observe(e, a), strict=True)),
                self.settings.action_type, scale=reward_scale(cfg)).to(self.device))  # fmt: skip

        def loss(d: Any) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
            own, ents = d.inputs["own"], d.inputs["ents"]
            if actor.continuous:
                a = ((actor(own, ents) - d.actions) ** 2).mean()
            else:
                a = -actor.distribution(own, ents).log_prob(d.actions).mean()
            c = ((critic(own, ents) - d.returns) ** 2).mean()
            return a + c, {"actor": a, "critic": c}

        params = list(actor.parameters()) + list(critic.parameters())
        history = fit(groups, loss, params, ws.epochs, ws.batch_size, ws.learning_rate,
                      self.settings.seed)  # fmt: skip
        if actor.continuous:
            with torch.no_grad():
                actor.log_std.fill_(ws.log_std)
        return sum(len(d) for d in groups), history

    # ------------------------------------------------------------------ training
    def learn(self, lifecycle: Any) -> None:
        """Stages until ``--steps`` game steps (module docstring)."""
        s, hp = self.settings, self.hp
        per_iter = self.iteration_steps()
        while self.steps < s.steps:
            K = stage_agent(self.agents, self.stage, hp.stage_grow)
            st = self._stage = Stage(self.config(K), s.n_games, s.action_type, s.aids,
                                     s.seed * 1000 + self.stage, self.episodes.get(K))  # fmt: skip
            print(f"relay-train: stage {self.stage}: K = {K} from {self.steps:,} game steps",
                  file=sys.stderr)  # fmt: skip
            stage_over = False
            while not stage_over and self.steps < s.steps:
                self.actor.train()
                stats = ppo_iteration(self.actor, self.critic, self.optim, st, self.ppo, self.steps,
                                      s.steps, self._recent.setdefault(K, deque(maxlen=100)),
                                      self.device)  # fmt: skip
                self.steps += per_iter
                self.stage_done += per_iter
                self.frames_per_k[K] = self.frames_per_k.get(K, 0) + per_iter
                for name, value in stats.items():
                    group = "train" if name in ("policy_loss", "value_loss", "entropy") else (
                        "rollout")  # fmt: skip
                    lifecycle.log(f"K_{K}/{group}/{name}", value, self.steps)
                stage_over = self.stage_done >= hp.stage_steps
                if stage_over:  # counted before any checkpoint of this step: it resumes after
                    lifecycle.log("train/stage_K", K, self.steps)
                    self.stage += 1
                    self.stage_done = 0
                    self.episodes[K], self._stage = st.engine.episodes_done(), None
                if not lifecycle.after_iteration(self.steps):
                    return

    # ------------------------------------------------------------------ the policy
    def eval_agents(self) -> tuple[list[int], list[int]]:
        return sorted(set(self.agents)), list(self.hp.eval_agents)

    def _cpu_actor(self) -> SetActor:
        return self.actor if self.device == "cpu" else copy.deepcopy(self.actor).cpu()

    def policy(self, config: RelayConfig) -> Any:
        return SetModelPolicy(self._cpu_actor().eval(), config)

    def export(self, path: Path, extra: dict[str, Any]) -> Path:
        K = self.agents[0]
        out = save_set_model(self._cpu_actor(), path, config=self.config(K),
                             n_agents_seen=sorted(self.frames_per_k) or [K],
                             frames_per_k=self.frames_per_k,
                             extra={**extra, "settings": self.settings.to_dict()})  # fmt: skip
        return out


def check(settings: RunSettings) -> None:
    """relay-train's framework check (``ValueError`` before the run folder is touched)."""
    set_hyperparams(settings)


def train(settings: RunSettings, run: RunFolder, options: Any) -> int:
    """relay-train's trainer for set-mappo: the run lifecycle
    (:mod:`relay_gym.training.lifecycle`) over a :class:`SetAdapter`; the exit status."""
    from relay_gym.training.lifecycle import run_lifecycle

    adapter = SetAdapter(settings)
    return run_lifecycle(adapter, settings, run, options,
                         best_min_success=adapter.hp.best_min_success)  # fmt: skip
