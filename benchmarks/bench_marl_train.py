"""Training throughput of BenchMARL on the relay game, learner included (issue 11).

    .venv/bin/python benchmarks/bench_marl_train.py [--algos mappo maddpg] [--agents 3 5 9]
        [--iters 3] [--repeats 1] [--threads 1 [2 ...]] [--plain-experiment] [--pettingzoo]
        [--set KEY=VALUE ...]

For each algorithm and K: one BenchMARL experiment with relay-train's shipped defaults
(``relay_gym/training/conf/defaults.yaml``: 6,000 frames per iteration, from 120 games for
MAPPO and 60 for MADDPG, and the algorithm's updates), on the native batched TorchRL env
(:class:`RelayTorchEnv`), scenario iso, built as relay-train builds it
(:func:`relay_gym.training.marl.experiment_parts` and its ``RunExperiment``);
``--plain-experiment`` runs BenchMARL's own ``Experiment`` on the same parts instead (the same
numbers learned, without relay-train's changes of speed); ``--set`` changes the measured settings
as relay-train's ``--set`` does.

``--threads`` is relay-train's ``threads`` setting (torch's intra-op threads; relay-train's
default is 1); several values give one row each, measured in turn. The frames per CPU-second
of a row with more than one thread count every thread's time, so there the wall-clock columns
of an idle machine are the figures to read. ``--repeats R`` measures each row R times (a new
experiment each time) and gives the medians, with the range of the frames per CPU-second and of
the mean frames/s. Two cores of an idle machine (``taskset`` pins a larger one to two)::

    taskset -c 0,1 .venv/bin/python benchmarks/bench_marl_train.py --algos mappo --agents 3 9
        --iters 5 --repeats 3 --threads 1 2    (one command line)

A BenchMARL callback stamps the end of every iteration (collection + training); the first
iteration (warm-up) is dropped and the table gives frames/s (game steps/s: one step of one game,
all K drones) and agent-steps/s (frames x K) over the others, with both medians per iteration
and the mean over all timed iterations, and frames per CPU-second of this process over the same
iterations (what one idle core would give; the wall-clock figures depend on what else runs).

``--pettingzoo`` adds the PettingZoo route for comparison: the same experiment on TorchRL's
``PettingZooWrapper`` around ``relay_gym.parallel_env`` (one game per env, BenchMARL's
``SerialEnv`` of as many as the native run has games), MAPPO only and K = 3 by default (it is slow).
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from benchmarl.experiment import Experiment
from benchmarl.experiment.callback import Callback
from torchrl.data import Composite

from relay_gym.training import marl
from relay_gym.training.algorithms import algorithm_names
from relay_gym.training.benchmarl_task import RelayTaskClass, task_game
from relay_gym.training.loader import TrainArgs, resolve_settings


class Stamps(Callback):
    """Time of the end of every iteration (after training)."""

    def __init__(self) -> None:
        super().__init__()
        self.t: list[float] = []
        self.cpu: list[float] = []

    def on_train_end(self, training_td, group):  # noqa: ANN001
        self.t.append(time.perf_counter())
        self.cpu.append(time.process_time())


class PettingZooRouteTask(RelayTaskClass):
    """The same relay task through TorchRL's PettingZooWrapper (one game per env)."""

    def get_env_fun(self, num_envs, continuous_actions, seed, device):  # noqa: ANN001
        from torchrl.envs.libs.pettingzoo import PettingZooWrapper

        from relay_gym.envs.pettingzoo_env import RelayParallelEnv

        game, observation, _ = task_game(self.name, dict(self.config))
        action_type = "continuous" if continuous_actions else "discrete"
        names = [f"drone_{k}" for k in range(game.n_agents)]

        def make():
            env = RelayParallelEnv(config=game, action_type=action_type, observation=observation)
            return PettingZooWrapper(
                env,
                categorical_actions=True,
                return_state=True,
                group_map={"agents": names},
                seed=seed,
                device=device,
            )

        return make

    def max_steps(self, env):  # noqa: ANN001
        game, _, _ = task_game(self.name, dict(self.config))
        return game.max_steps

    def group_map(self, env):  # noqa: ANN001
        return env.group_map

    def observation_spec(self, env):  # noqa: ANN001
        spec = env.observation_spec.clone()
        for key in list(spec["agents"].keys()):
            if key != "observation":
                del spec["agents", key]
        for key in list(spec.keys()):
            if key != "agents":
                del spec[key]
        return spec

    def state_spec(self, env):  # noqa: ANN001
        return Composite({"state": env.observation_spec["state"].clone()})

    def action_spec(self, env):  # noqa: ANN001
        return env.full_action_spec

    @staticmethod
    def log_info(batch):  # noqa: ANN001
        return {}


def measure(algo: str, K: int, iters: int, pettingzoo: bool, plain: bool = False,
            overrides: tuple[str, ...] = ()) -> dict[str, float]:  # fmt: skip
    """Frames/s of ``iters`` timed iterations (after one warm-up) of ``algo`` at K drones, with
    relay-train's settings for (algo, iso, K) and ``overrides`` (its ``--set``)."""
    defaults = resolve_settings(TrainArgs(algo=algo, agents=K, overrides=list(overrides)))
    batch = marl.frames_per_batch(defaults)
    settings = defaults.replace(steps=batch * (iters + 1), checkpoint_every=10**12)
    with tempfile.TemporaryDirectory() as tmp:
        parts = marl.experiment_parts(settings, Path(tmp))
        parts["config"] = dataclasses.replace(parts["config"], checkpoint_at_end=False)
        if pettingzoo:
            parts["task"] = PettingZooRouteTask(parts["task"].name, parts["task"].config)
        stamps = Stamps()
        if plain:
            exp = Experiment(**parts, callbacks=[stamps])
        else:
            exp = marl.RunExperiment(**parts, callbacks=[stamps], run_dir=Path(tmp),
                                     on_checkpoint=lambda experiment: None)  # fmt: skip
        with marl._quiet_benchmarl_bar():
            exp.run()
    dt = np.diff(np.asarray(stamps.t))  # seconds of iterations 2 .. iters + 1
    cpu = np.diff(np.asarray(stamps.cpu))  # CPU seconds of this process, same iterations
    return {
        "median_fps": batch / float(np.median(dt)),
        "mean_fps": batch * len(dt) / float(dt.sum()),
        "cpu_fps": batch * len(cpu) / float(cpu.sum()),
    }


def repeated(runs: list[dict[str, float]]) -> dict[str, float]:
    """Medians over ``runs`` of each figure, with the range of ``cpu_fps`` and ``mean_fps``."""
    out = {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
    for key in ("cpu_fps", "mean_fps"):
        out[f"{key}_min"] = min(r[key] for r in runs)
        out[f"{key}_max"] = max(r[key] for r in runs)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument(
        "--algos", nargs="+", default=["mappo", "maddpg"], choices=algorithm_names("benchmarl")
    )
    p.add_argument("--agents", nargs="+", type=int, default=[3, 5, 9])
    p.add_argument("--iters", type=int, default=3, help="timed iterations (after one warm-up)")
    p.add_argument("--repeats", type=int, default=1, help="experiments per row (medians)")
    p.add_argument("--pettingzoo", action="store_true", help="add the PettingZoo route rows")
    p.add_argument("--pettingzoo-agents", nargs="+", type=int, default=[3])
    p.add_argument("--threads", nargs="+", type=int, default=[1],
                   help="torch threads: relay-train's threads setting (default 1); several "
                        "give one row each, measured in turn")  # fmt: skip
    p.add_argument("--plain-experiment", action="store_true",
                   help="BenchMARL's own Experiment instead of relay-train's")  # fmt: skip
    p.add_argument("--set", dest="overrides", nargs="+", action="extend", default=[],
                   metavar="KEY=VALUE",
                   help="relay-train --set overrides of the measured settings, e.g. "
                        "hyperparams.experiment.on_policy_n_minibatch_iters=2")  # fmt: skip
    args = p.parse_args()
    args.threads = list(dict.fromkeys(args.threads))  # each thread count once
    plain = args.plain_experiment
    cases = [("native", algo, K) for algo in args.algos for K in args.agents]
    if args.pettingzoo:
        cases += [("pettingzoo", "mappo", K) for K in args.pettingzoo_agents]
    rows = []
    for route, algo, K in cases:
        runs: dict[int, list[dict[str, float]]] = {t: [] for t in args.threads}
        for _ in range(args.repeats):  # the thread counts in turn, so drifts in load hit all
            for t in args.threads:
                torch.set_num_threads(t)
                iters = 1 if route == "pettingzoo" else args.iters
                runs[t].append(measure(algo, K, iters, route == "pettingzoo", plain=plain,
                                       overrides=tuple(args.overrides)))  # fmt: skip
        for t in args.threads:
            label = f"{route}, {t} thread{'s' * (t > 1)}" if len(args.threads) > 1 else route
            rows.append((label, algo, K, repeated(runs[t])))
    games = {algo: resolve_settings(TrainArgs(algo=algo)).n_games for algo in args.algos}
    experiment = "BenchMARL's Experiment" if plain else "relay-train's RunExperiment"
    threads = ", ".join(map(str, args.threads))
    print(f"torch threads: {threads}; {experiment}; frames per iteration: 6,000; "
          f"games: {games}; timed iterations: {args.iters} (PettingZoo: 1) after one warm-up; "
          f"repeats: {args.repeats} (medians)"
          + (f"; --set {' '.join(args.overrides)}" if args.overrides else ""))  # fmt: skip
    print()
    spread = args.repeats > 1
    extra = " | frames/s (mean), range | frames per CPU-second, range" if spread else ""
    print("| route | algorithm | K | frames/s (median it.) | frames/s (mean) | agent-steps/s "
          f"| frames per CPU-second{extra} |")  # fmt: skip
    print("|---|---|---|---|---|---|---|" + ("---|---|" if spread else ""))
    for route, algo, K, m in rows:
        cells = (f"| {route} | {algo} | {K} | {m['median_fps']:,.0f} | {m['mean_fps']:,.0f} | "
                 f"{m['mean_fps'] * K:,.0f} | {m['cpu_fps']:,.0f} |")  # fmt: skip
        if spread:
            cells += (f" {m['mean_fps_min']:,.0f} - {m['mean_fps_max']:,.0f} | "
                      f"{m['cpu_fps_min']:,.0f} - {m['cpu_fps_max']:,.0f} |")  # fmt: skip
        print(cells)


if __name__ == "__main__":
    main()
