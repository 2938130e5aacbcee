"""relay_gym.training.settings, loader and frameworks: one typed RunSettings from the defaults
table, the hyperparameter file and --set; numbers read as numbers; unknown keys and bad values
refused in one line at every level; the defaults table's lookup; the framework registry."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from relay_gym.training import algorithms, frameworks
from relay_gym.training.loader import TrainArgs, load_settings, merge_layers, resolve_settings
from relay_gym.training.settings import EvalSettings, RunSettings, WarmStartSettings, yaml_load


def _load(*overrides: str, algo: str = "ppo", **kw) -> RunSettings:  # noqa: ANN003
    return resolve_settings(TrainArgs(algo=algo, overrides=list(overrides), **kw))


# ------------------------------------------------------------------------- numbers
EXPONENTS = [("1e-4", 1e-4), ("1e5", 1e5), ("2.5E3", 2500.0), ("-3e-2", -0.03),
             (".5e-3", 5e-4), ("1.0e5", 1e5)]  # fmt: skip


@pytest.mark.parametrize("text,value", EXPONENTS)
def test_exponents_without_a_dot_or_sign_are_numbers(text, value) -> None:
    # plain YAML 1.1 reads 1e-4 as the string '1e-4' (it needs a dot and a signed exponent)
    assert yaml_load(text) == value and isinstance(yaml_load(text), float)
    s = _load(f"hyperparams.learning_rate={text}")
    assert s.hyperparams["learning_rate"] == value
    assert isinstance(s.hyperparams["learning_rate"], float)


def test_numbers_in_a_settings_file_and_integral_floats_for_integers(tmp_path) -> None:
    f = tmp_path / "hp.yaml"
    f.write_text("hyperparams:\n  ent_coef: 1e-3\ncheckpoint_every: 2e4\neval: {every: 1e4}\n")
    s = _load(hyperparams=str(f))
    assert s.hyperparams["ent_coef"] == 0.001
    assert s.checkpoint_every == 20_000 and isinstance(s.checkpoint_every, int)
    assert s.eval.every == 10_000 and isinstance(s.eval.every, int)
    with pytest.raises(ValueError, match="checkpoint_every: got 2.5"):
        _load("checkpoint_every=2.5")


# ------------------------------------------------------------------------- strictness
@pytest.mark.parametrize(
    "override,key",
    [
        ("nosuchkey=1", "nosuchkey"),
        ("n_game=32", "n_game"),  # a typo of n_games
        ("eval.n_state=20", "n_state"),
        ("aids.bonus={shares: 0.5}", "shares"),
        ("aids.curriculm=true", "curriculm"),
        ("warm_start={epoch: 3}", "epoch"),
    ],
)
def test_unknown_keys_are_refused_at_every_level(override, key) -> None:
    with pytest.raises(ValueError, match=key):
        _load(override)


def test_unknown_keys_in_a_file_are_refused(tmp_path) -> None:
    f = tmp_path / "hp.yaml"
    f.write_text("eval: {every: 100, n_stats: 3}\n")
    with pytest.raises(ValueError, match="n_stats"):
        _load(hyperparams=str(f))
    f.write_text("n_game: 3\n")
    with pytest.raises(ValueError, match="n_game"):
        _load(hyperparams=str(f))


@pytest.mark.parametrize(
    "override,message",
    [
        ("aids=5", "aids: got 5; expected a mapping"),
        ("eval=3", "eval: got 3"),
        ("n_games=0", "n_games: got 0"),
        ("n_games=true", "n_games: got True"),
        ("horizon_factor=-1", "horizon_factor: got -1"),
        ("hyperparams=[1, 2]", "hyperparams: got [1, 2]"),
        ("observation=pixels", "observation: got 'pixels'"),
        ("aids.bonus.share=2", "share"),
        ("eval.n_states=-1", "eval.n_states: got -1"),
        ("seed=3", "command-line option"),
        ("hyperparams..gamma=1", "empty part"),
    ],
)
def test_bad_values_are_one_clear_error(override, message) -> None:
    with pytest.raises(ValueError) as exc:
        _load(override)
    text = str(exc.value)
    assert message in text and "\n" not in text


def test_the_file_must_be_for_the_algorithm(tmp_path) -> None:
    f = tmp_path / "hp.yaml"
    f.write_text("algo: sac\nn_games: 3\n")
    with pytest.raises(ValueError, match="is for algo 'sac'"):
        _load(hyperparams=str(f))
    f.write_text("[1, 2]\n")
    with pytest.raises(ValueError, match="expected a mapping"):
        _load(hyperparams=str(f))


def test_horizon_factor_is_a_setting_both_frameworks_train_at(tmp_path) -> None:
    s = _load("horizon_factor=1.5")
    assert s.horizon_factor == 1.5
    from relay_gym.training.sb3_train import training_config

    # T_max = ceil(C_time * T_ref): 1.5 / 1.0 of the default training horizon's
    base = training_config(_load())
    longer = training_config(s)
    assert longer.horizon_factor == 1.5 and base.horizon_factor == 1.0
    assert longer.max_steps > base.max_steps
    pytest.importorskip("benchmarl")
    from relay_gym.training.marl import make_task

    task = make_task(_load("horizon_factor=1.5", algo="mappo"))
    assert task.config["horizon_factor"] == 1.5


def test_settings_are_frozen_and_round_trip() -> None:
    s = _load("aids.bonus=true", "warm_start={n_states: 5}", algo="td3")
    with pytest.raises(AttributeError):
        s.n_games = 3  # type: ignore[misc]
    assert RunSettings.from_dict(s.to_dict()) == s
    assert s.warm_start is not None and s.warm_start.n_states == 5
    assert s.warm_start.epochs == 10  # the field default
    assert s.aids.bonus is not None and s.aids.bonus.share == pytest.approx(1 / 3)
    assert s.eval == EvalSettings()


# ------------------------------------------------------------------------- the table
def test_the_shipped_table_gives_each_algorithm_its_defaults() -> None:
    # the values of the first training round (issues 10, 11: settings.DEFAULTS, conf/marl)
    td3, sources = load_settings(TrainArgs(algo="td3", agents=3))
    assert td3.action_type == "continuous" and td3.n_games == 16
    assert td3.hyperparams == {"learning_starts": 1000, "batch_size": 256, "train_freq": 1,
                               "gradient_steps": 1, "buffer_size": 300000}  # fmt: skip
    assert sources["defaults"] == ["defaults.yaml td3.base"]
    assert sources["set_by"]["hyperparams.batch_size"] == "defaults.yaml td3.base"
    sac = resolve_settings(TrainArgs(algo="sac"))
    assert (sac.action_type, sac.n_games, sac.hyperparams["buffer_size"]) == (
        "continuous", 16, 300_000)  # fmt: skip
    mappo, sources = load_settings(TrainArgs(algo="mappo", overrides=["n_games=7"]))
    assert mappo.n_games == 7 and mappo.hyperparams["frames_per_batch"] == 6000
    assert mappo.hyperparams["experiment"]["gamma"] == 0.99
    assert sources["set_by"]["n_games"] == "--set n_games=7"
    maddpg = resolve_settings(TrainArgs(algo="maddpg"))
    assert (maddpg.observation, maddpg.action_type, maddpg.n_games) == (
        "maddpg", "continuous", 60)  # fmt: skip
    with pytest.raises(ValueError, match="--defaults: got 'none'"):
        load_settings(TrainArgs(algo="mappo", defaults="none"))
    for algo in frameworks.algorithm_names():
        assert frameworks.table_defaults(algo, "iso", 3)[0].source == f"defaults.yaml {algo}.base"


@pytest.mark.parametrize("algo", algorithms.algorithm_names())  # every record
@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
@pytest.mark.parametrize("k", [1, 3, 5, 9])
def test_the_defaults_are_the_learner_alone(algo, scenario, k) -> None:
    # issue 30: no algorithm, scenario or K imitates an expert unless --warm-start asks
    s, sources = load_settings(TrainArgs(algo=algo, scenario=scenario, agents=k))
    assert s.warm_start is None and s.recipe == "from scratch"
    assert not any("warm_start" in name for name in sources["defaults"])


def test_the_from_scratch_entries_of_mappo_ppo_and_ippo() -> None:
    # PPO and A2C: their base entries (discrete actions, SB3's learning rate)
    ppo, sources = load_settings(TrainArgs(algo="ppo", scenario="dir-jam", agents=7))
    assert sources["defaults"] == ["defaults.yaml ppo.base"]
    assert ppo.action_type == "discrete" and "learning_rate" not in ppo.hyperparams
    assert ppo.hyperparams["policy_kwargs"] == {"net_arch": [64, 64]}
    a2c = resolve_settings(TrainArgs(algo="a2c", agents=1))
    assert (a2c.action_type, a2c.hyperparams) == ("discrete", {"n_steps": 8})
    # PPO at iso K = 1: entropy 0.01, lr 3e-4, 128 x 128; at iso K = 3 the paper's aids counted
    # in episodes of each game (bonus 3,140, curriculum 4,690) at a constant lr 3e-4, so no
    # setting depends on --steps; at K = 5 the aids and a linearly falling lr as shares of it
    p1 = resolve_settings(TrainArgs(algo="ppo", agents=1))
    assert (p1.hyperparams["ent_coef"], p1.hyperparams["learning_rate"]) == (0.01, 3e-4)
    assert p1.aids.bonus is None and p1.warm_start is None
    p3 = resolve_settings(TrainArgs(algo="ppo", agents=3))
    assert p3.hyperparams["learning_rate"] == 3e-4
    assert (p3.aids.bonus.share, p3.aids.bonus.episodes) == (None, 3140)
    assert (p3.aids.curriculum.share, p3.aids.curriculum.episodes) == (None, 4690)
    assert p3.warm_start is None and p3.action_type == "discrete"
    p5 = resolve_settings(TrainArgs(algo="ppo", agents=5))
    assert p5.hyperparams["learning_rate"] == "lin_3e-4"
    assert (p5.aids.bonus.share, p5.aids.curriculum.share) == (pytest.approx(1 / 3), 0.5)
    # MAPPO: the paper's aids in every scenario at K = 1-9, counted in episodes of each game
    # (bonus in the first 150, curriculum from 0.5 to 2.0 over the first 250), the base's
    # discrete actions, lr 3e-4 and entropy 0.01
    for scenario, k in (("iso", 1), ("iso", 3), ("dir", 7), ("iso-jam", 9), ("dir-jam", 5)):
        m, sources = load_settings(TrainArgs(algo="mappo", scenario=scenario, agents=k))
        assert sources["defaults"] == ["defaults.yaml mappo.base", "defaults.yaml mappo.*.1-9"]
        assert m.aids.bonus is not None and m.aids.bonus.share is None
        assert (m.aids.bonus.episodes, m.aids.curriculum.episodes) == (150, 250)
        assert (m.aids.curriculum.start, m.aids.curriculum.end) == (0.5, 2.0)
        assert (m.action_type, m.eval.every, m.n_games) == ("discrete", 250_000, 120)
        assert m.hyperparams["experiment"]["lr"] == 3e-4
        assert m.hyperparams["algorithm"] == {"entropy_coef": 0.01}
    # in dir-jam at K = 7 to 9 and dir at K = 9 the reference code's longer windows: 417 episodes
    # per game for the bonus and the curriculum, the rest as above
    for scenario, k, entry in (
        ("dir-jam", 7, "dir-jam.7-9"),
        ("dir-jam", 9, "dir-jam.7-9"),
        ("dir", 9, "dir.9"),
    ):
        m, sources = load_settings(TrainArgs(algo="mappo", scenario=scenario, agents=k))
        assert sources["defaults"][-1] == f"defaults.yaml mappo.{entry}"
        assert (m.aids.bonus.episodes, m.aids.curriculum.episodes) == (417, 417)
        assert (m.aids.bonus.deliver, m.aids.curriculum.end) == (1.0, 2.0)
        assert m.hyperparams["algorithm"] == {"entropy_coef": 0.01}
    m = resolve_settings(TrainArgs(algo="mappo", scenario="iso", agents=10))
    assert m.aids.bonus is None and m.aids.curriculum is None
    # IPPO: the aids at iso K = 3 only
    assert resolve_settings(TrainArgs(algo="ippo", agents=3)).aids.bonus is not None
    assert resolve_settings(TrainArgs(algo="ippo", agents=5)).aids.bonus is None
    # set-mappo: discrete, 50,000 game steps per stage, MAPPO's aids in episodes (150, 250);
    # with the warm start no aids
    sm = resolve_settings(TrainArgs(algo="set-mappo", stage_agents=[1, 3, 5]))
    assert (sm.action_type, dict(sm.hyperparams)) == (
        "discrete", {"stage_steps": 50_000, "stage_agents": [1, 3, 5]})  # fmt: skip
    assert (sm.aids.bonus.share, sm.aids.bonus.episodes) == (None, 150)
    assert (sm.aids.curriculum.share, sm.aids.curriculum.episodes) == (None, 250)
    assert (sm.aids.curriculum.start, sm.aids.curriculum.end) == (0.5, 2.0)
    sw = resolve_settings(TrainArgs(algo="set-mappo", stage_agents=[1, 3], warm_start="planner"))
    assert sw.aids.bonus is None and sw.aids.curriculum is None
    # iso-jam adds the curriculum over team size: a K more every 4 stages
    sj = resolve_settings(TrainArgs(algo="set-mappo", scenario="iso-jam", agents=9,
                                    stage_agents=[1, 2, 3]))  # fmt: skip
    assert dict(sj.hyperparams) == {"stage_steps": 50_000, "stage_grow": 4,
                                    "stage_agents": [1, 2, 3]}  # fmt: skip
    dj = resolve_settings(TrainArgs(algo="set-mappo", scenario="dir-jam", agents=9,
                                    stage_agents=[1, 2]))  # fmt: skip
    assert dict(dj.hyperparams)["stage_grow"] == 4
    dd = resolve_settings(TrainArgs(algo="set-mappo", scenario="dir", agents=9,
                                    stage_agents=[1, 2]))  # fmt: skip
    assert dict(dd.hyperparams)["stage_grow"] == 4
    djw = resolve_settings(TrainArgs(algo="set-mappo", scenario="dir-jam", agents=9,
                                     stage_agents=[1, 2], warm_start="planner"))  # fmt: skip
    assert dict(djw.hyperparams)["stage_grow"] == 0


def test_the_warm_start_option_brings_its_fine_tune_settings() -> None:
    # MAPPO: continuous actions, no aids, lr 3e-5, entropy 0, clip 0.1 come with the option
    mappo, sources = load_settings(TrainArgs(algo="mappo", agents=3, warm_start="planner"))
    assert sources["defaults"] == ["defaults.yaml mappo.base", "defaults.yaml mappo.*.1-9",
                                   "defaults.yaml mappo.warm_start.base"]  # fmt: skip
    assert mappo.warm_start is not None and mappo.warm_start.expert == "planner"
    assert (mappo.warm_start.n_states, mappo.warm_start.batch_size) == (4000, 512)
    assert mappo.recipe == "warm start from planner"
    assert mappo.action_type == "continuous" and mappo.aids.bonus is None
    assert mappo.hyperparams["experiment"]["lr"] == 3e-5
    assert mappo.hyperparams["experiment"]["on_policy_minibatch_size"] == 1000
    assert mappo.hyperparams["algorithm"] == {"entropy_coef": 0.0, "clip_epsilon": 0.1}
    assert sources["set_by"]["warm_start.expert"] == "--warm-start planner"
    # at iso K = 9 one pass over each batch (the section's own entry); in dir the base's four
    k9, sources = load_settings(TrainArgs(algo="mappo", agents=9, warm_start="planner"))
    assert sources["defaults"][-1] == "defaults.yaml mappo.warm_start.iso.9"
    assert k9.hyperparams["experiment"]["on_policy_n_minibatch_iters"] == 1
    dir9 = resolve_settings(TrainArgs(algo="mappo", scenario="dir", agents=9,
                                      warm_start="planner"))  # fmt: skip
    assert dir9.hyperparams["experiment"]["on_policy_n_minibatch_iters"] == 4
    # without the option none of it: the same command from scratch
    plain = resolve_settings(TrainArgs(algo="mappo", agents=9))
    assert plain.hyperparams["experiment"]["on_policy_n_minibatch_iters"] == 4
    assert (plain.action_type, plain.hyperparams["experiment"]["lr"]) == ("discrete", 3e-4)
    # PPO: train/ppo_bc_slot.yaml's settings; A2C the same at lr 1e-5
    ppo = resolve_settings(TrainArgs(algo="ppo", warm_start="baseline"))
    assert ppo.hyperparams == {"n_steps": 64, "n_epochs": 4, "batch_size": 2048,
                               "learning_rate": 5e-5, "gae_lambda": 0.95, "clip_range": 0.1,
                               "ent_coef": 0.0,
                               "policy_kwargs": {"net_arch": [128, 128]}}  # fmt: skip
    assert ppo.warm_start.expert == "baseline" and ppo.action_type == "continuous"
    a2c = resolve_settings(TrainArgs(algo="a2c", agents=1, warm_start="planner"))
    assert a2c.hyperparams["learning_rate"] == 1e-5 and a2c.hyperparams["n_steps"] == 16
    # SAC has no section: the expert and the warm start's own defaults
    sac = resolve_settings(TrainArgs(algo="sac", warm_start="planner"))
    assert sac.warm_start == WarmStartSettings(expert="planner")
    # --defaults base: the sections' base entries alone
    first, sources = load_settings(TrainArgs(algo="mappo", agents=9, defaults="base",
                                             warm_start="planner"))  # fmt: skip
    assert sources["defaults"] == [
        "defaults.yaml mappo.base",
        "defaults.yaml mappo.warm_start.base",
    ]
    assert first.hyperparams["experiment"]["on_policy_n_minibatch_iters"] == 4


@pytest.mark.parametrize("args,message", [
    ({"algo": "maddpg", "warm_start": "planner"}, "maddpg takes no warm start"),
    ({"algo": "mappo", "warm_start": "teacher"}, "--warm-start: got 'teacher'"),
    ({"algo": "mappo", "warm_start": "planner", "overrides": ["warm_start=null"]},
     "sets warm_start to null"),
    ({"algo": "ppo", "warm_start": "planner", "overrides": ["warm_start.expert=baseline"]},
     "names the expert 'baseline'"),
])  # fmt: skip
def test_a_warm_start_option_that_cannot_hold_is_refused(args, message) -> None:
    with pytest.raises(ValueError, match=message):
        load_settings(TrainArgs(**args))


def test_table_entries_merge_from_general_to_specific(tmp_path) -> None:
    table = tmp_path / "defaults.yaml"
    table.write_text(yaml.safe_dump({"ppo": {
        "base": {"n_games": 1, "hyperparams": {"n_steps": 8}},
        "scenarios": {
            "*": {"*": {"n_games": 2}, "2-9": {"n_games": 3}, "3-4": {"n_games": 4}},
            "iso": {"5+": {"n_games": 5}, 3: {"n_games": 6, "hyperparams": {"gamma": 0.9}}},
        },
    }}))  # fmt: skip

    def chosen(scenario: str, k: int) -> tuple[list[str], dict]:
        layers = frameworks.table_defaults("ppo", scenario, k, table=table)
        merged, _ = merge_layers(layers)
        return [layer.source.split(" ", 1)[1] for layer in layers], merged

    names, merged = chosen("iso", 3)
    # base; any scenario: "*", then the wider range 2-9, then 3-4; iso: the exact K
    assert names == ["ppo.base", "ppo.*.*", "ppo.*.2-9", "ppo.*.3-4", "ppo.iso.3"]
    assert merged == {"n_games": 6, "hyperparams": {"n_steps": 8, "gamma": 0.9}}
    assert chosen("dir", 3)[1]["n_games"] == 4
    assert chosen("dir", 9)[1]["n_games"] == 3
    assert chosen("dir", 12)[1]["n_games"] == 2
    assert chosen("iso", 12)[0][-1] == "ppo.iso.5+"
    assert chosen("iso", 1)[1] == {"n_games": 2, "hyperparams": {"n_steps": 8}}


@pytest.mark.parametrize("bad,message", [
    ({"nosuchalgo": {"base": {}}}, "nosuchalgo"),
    ({"ppo": {"bsae": {}}}, "bsae"),
    ({"ppo": {"scenarios": {"isso": {3: {}}}}}, "isso"),
    ({"ppo": {"scenarios": {"iso": {"3..5": {}}}}}, "3..5"),
    ({"ppo": {"scenarios": {"iso": {"5-3": {}}}}}, "empty"),
    ({"maddpg": {"warm_start": {"base": {}}}}, "maddpg takes no warm start"),
    ({"ppo": {"warm_start": {"bsae": {}}}}, "bsae"),
    ({"ppo": {"warm_start": {"scenarios": {"isso": {3: {}}}}}}, "ppo.warm_start.scenarios.isso"),
])  # fmt: skip
def test_a_bad_table_is_one_clear_error(tmp_path, bad, message) -> None:
    table = tmp_path / "t.yaml"
    table.write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError, match=message):
        frameworks.table_defaults("ppo", "iso", 3, table=table)


def test_the_registry_names_each_algorithm_once() -> None:
    names = [a for f in frameworks.FRAMEWORKS for a in f.algorithms]
    assert sorted(names) == sorted(set(names)) == frameworks.algorithm_names()
    algos = {"ppo", "a2c", "sac", "td3", "mappo", "maddpg", "ippo", "masac", "set-mappo"}
    assert algos == set(names)
    assert frameworks.framework_of("mappo").name == "benchmarl"
    with pytest.raises(ValueError, match="allowed"):
        frameworks.framework_of("dqn")


# ------------------------------------------------------------------------- property
_KEYS = ["n_games", "observation", "view", "critic", "action_type", "horizon_factor",
         "checkpoint_every", "hyperparams", "hyperparams.learning_rate", "eval", "eval.every",
         "eval.n_states", "eval.seed", "aids", "aids.bonus", "aids.bonus.share",
         "aids.bonus.receive", "aids.curriculum", "aids.curriculum.start", "warm_start",
         "warm_start.epochs", "warm_start.expert", "nosuchkey", "eval.bogus"]  # fmt: skip
_scalars = (st.none() | st.booleans() | st.integers(-10**6, 10**6)
            | st.floats(allow_nan=False) | st.text(max_size=6)
            | st.sampled_from(["local", "slot", "game", "discrete", "baseline"]))  # fmt: skip
_values = st.recursive(
    _scalars, lambda inner: st.lists(inner, max_size=3)
    | st.dictionaries(st.sampled_from(["every", "share", "bonus", "x", "n_states", "epochs"])
                      | st.text(max_size=3), inner, max_size=3),
    max_leaves=6,
)  # fmt: skip


@hsettings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(_KEYS), _values), max_size=4))
def test_any_yaml_value_loads_or_is_one_clear_error(pairs) -> None:
    overrides = [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...')}"
                 .strip() for k, v in pairs]  # fmt: skip
    try:
        s = _load(*overrides)
    except ValueError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert isinstance(s, RunSettings)
    assert RunSettings.from_dict(s.to_dict()) == s
    assert s.n_games >= 1 and s.checkpoint_every >= 1 and s.eval.every >= 1
    assert math.isfinite(s.horizon_factor) and s.horizon_factor > 0


@pytest.mark.parametrize("name,expert", [
    ("ppo_slot_iso_K3.yaml", None), ("ppo_slot_iso_K3_big.yaml", None),
    ("ppo_slot_iso_K3_lr_decay.yaml", None), ("defaults/ppo_iso_K3.yaml", None),
    ("ppo_bc_slot.yaml", "baseline"),
])  # fmt: skip
def test_shipped_ppo_files_keep_their_warm_start(name, expert) -> None:
    # a recipe file's own warm start (ppo_bc_slot.yaml: its settings, the expert's default)
    path = Path(__file__).resolve().parents[2] / "train" / name
    s, sources = load_settings(TrainArgs(algo="ppo", hyperparams=str(path)))
    assert (None if s.warm_start is None else s.warm_start.expert) == expert
    assert not any("warm_start" in layer for layer in sources["defaults"])


def test_repeated_set_options_all_count_and_later_ones_win():
    from relay_gym.training.cli import build_parser
    from relay_gym.training.loader import TrainArgs

    args = build_parser().parse_args(["--algo", "ppo", "--out", "r", "--set", "n_games=8",
                                      "seed_x=1", "--set", "n_games=16"])  # fmt: skip
    assert args.overrides == ["n_games=8", "seed_x=1", "n_games=16"]
    s = resolve_settings(TrainArgs(algo="ppo", overrides=["n_games=8", "threads=2",
                                                          "n_games=16"]))  # fmt: skip
    assert (s.n_games, s.threads) == (16, 2)


# ------------------------------------------------------------------------- shipped recipes
TRAIN = Path(__file__).resolve().parents[2] / "train"


@pytest.mark.parametrize("name", ["paper_mappo.yaml", "defaults/mappo_iso_K3.yaml"])
def test_mappo_recipe_files_train_from_scratch(name) -> None:
    for k in (1, 3, 9):
        s = resolve_settings(TrainArgs(algo="mappo", agents=k, hyperparams=str(TRAIN / name)))
        frameworks.check_settings(s)
        assert s.warm_start is None and s.action_type == "discrete"
        assert s.aids.bonus is not None and s.aids.curriculum is not None
    paper = resolve_settings(TrainArgs(algo="mappo", hyperparams=str(TRAIN / "paper_mappo.yaml")))
    # SPEC.md, "The published figures": lr 5e-5, 15 passes of 400, entropy 0.2 x 0.995 per
    # batch, lambda 0.9, clip 0.2, 10 environments, the aids for 5,000 episodes per game with
    # each drone paid its own bonus
    exp, alg = paper.hyperparams["experiment"], paper.hyperparams["algorithm"]
    assert (exp["lr"], exp["on_policy_n_minibatch_iters"], exp["on_policy_minibatch_size"]) == (
        5e-5, 15, 400)  # fmt: skip
    assert (alg["entropy_coef"], alg["entropy_decay"], alg["lmbda"], alg["clip_epsilon"]) == (
        0.2, 0.995, 0.9, 0.2)  # fmt: skip
    assert paper.n_games == 10
    assert (paper.aids.bonus.episodes, paper.aids.bonus.credit) == (5000, "drone")
    assert paper.aids.curriculum.episodes == 5000


def test_every_shipped_recipe_file_passes_its_frameworks_checks() -> None:
    files = sorted([*TRAIN.glob("*.yaml"), *(TRAIN / "defaults").glob("*.yaml")])
    assert len(files) >= 10
    for path in files:
        algo = yaml.safe_load(path.read_text()).get("algo")
        for a in [algo] if algo else ["mappo", "ippo", "maddpg", "ppo"]:
            settings = resolve_settings(TrainArgs(algo=a, agents=3, hyperparams=str(path)))
            frameworks.check_settings(settings)


# ------------------------------------------------------------------------- registries
def test_the_algorithm_records_say_what_each_algorithm_is() -> None:
    records = {r.name: r for r in algorithms.algorithm_records()}
    assert set(records) == {"ppo", "a2c", "sac", "td3", "mappo", "maddpg", "ippo", "masac",
                            "set-mappo"}  # fmt: skip
    assert {n for n, r in records.items() if r.on_policy} == {"ppo", "a2c", "mappo", "ippo",
                                                              "set-mappo"}  # fmt: skip
    # the warm start exists for SB3, MAPPO / IPPO and the set trainer
    assert algorithms.warm_start_algorithms() == ["a2c", "ippo", "mappo", "ppo", "sac",
                                                  "set-mappo", "td3"]  # fmt: skip
    assert algorithms.algorithm_names("sb3") == ["a2c", "ppo", "sac", "td3"]
    assert algorithms.algorithm_names("benchmarl") == ["ippo", "maddpg", "mappo", "masac"]
    assert records["ppo"].library_class == "stable_baselines3:PPO"
    assert [n for n, r in records.items() if r.team_sizes] == ["set-mappo"]
    with pytest.raises(ValueError, match="--algo: got 'dqn'; allowed: a2c, ippo"):
        algorithms.algorithm_record("dqn")


@pytest.mark.parametrize("algo,hyperparams,message", [
    ("set-mappo", {"lr": "1e-4x"}, "hyperparams.lr: got '1e-4x'; allowed: a number"),
    ("set-mappo", {"stage_agents": [1, "three"]}, "hyperparams.stage_agents"),
    ("set-mappo", {"learning_rate": 1e-4}, "unknown keys ['learning_rate']"),
    ("mappo", {"frames_per_batch": 6000.5}, "frames_per_batch: got 6000.5; allowed: an integer"),
    ("mappo", {"experiment": 3}, "hyperparams.experiment: got 3; allowed: a mapping"),
    ("mappo", {"n_steps": 3}, "unknown keys ['n_steps']"),
    ("ppo", {"n_steps": True}, "hyperparams.n_steps: got True"),
    ("sac", {"ent_coef": [1]}, "hyperparams.ent_coef"),
])  # fmt: skip
def test_hyperparams_are_checked_by_the_record_s_types(algo, hyperparams, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        algorithms.check_hyperparams(algo, hyperparams)


def test_hyperparams_of_the_right_types_pass() -> None:
    algorithms.check_hyperparams(
        "set-mappo",
        {"lr": 1e-4, "stage_steps": 5e4, "clip": 1, "stage_agents": [1, 3], "eval_agents": None},
    )
    algorithms.check_hyperparams("ppo", {"learning_rate": "lin_3e-4", "target_kl": 0.01})
    algorithms.check_hyperparams("sac", {"ent_coef": "auto", "train_freq": [1, "step"]})


def test_settings_reference_lists_every_field_as_declared() -> None:
    from relay_gym.training.settings import settings_reference, settings_reference_markdown

    rows = {r["key"]: r for r in settings_reference()}
    assert list(rows) == list(RunSettings.keys())
    assert all(r["doc"] for r in rows.values())
    assert (rows["n_games"]["default"], rows["device"]["default"]) == ("64", "auto")
    assert rows["eval"]["default"] == "{every: 50000, n_states: 200, seed: 31415}"
    assert (
        rows["warm_start"]["default"] == "null" and rows["warm_start"]["option"] == "--warm-start"
    )
    assert rows["scenario"]["allowed"] == "iso, iso-jam, dir, dir-jam"
    table = settings_reference_markdown().splitlines()
    assert len(table) == 2 + len(rows) and table[0].startswith("| key | default |")


def test_scenario_records_give_names_flags_and_ids() -> None:
    from relay_gym.core.config import SCENARIOS, RelayConfig
    from relay_gym.core.scenarios import scenario_record

    assert SCENARIOS == {"iso": (False, False), "iso-jam": (False, True), "dir": (True, False),
                         "dir-jam": (True, True)}  # fmt: skip
    for name, (directional, jammer) in SCENARIOS.items():
        config = RelayConfig(n_agents=2, directional=directional, jammer=jammer)
        assert config.scenario == name
        assert RelayConfig.for_scenario(name, n_agents=2) == config
    assert scenario_record("dir-jam").gym_id == "relay_gym/RelayDirJam-v0"
    assert scenario_record("iso-jam").task_name == "iso_jam"
    with pytest.raises(ValueError, match="scenario: got 'isojam'"):
        scenario_record("isojam")


def test_the_algorithm_table_has_a_row_per_record() -> None:
    from relay_gym.training.algorithms import algorithms_markdown

    rows = algorithms_markdown().splitlines()[2:]
    assert [r.split("|")[1].strip() for r in rows] == [
        "`a2c`", "`ippo`", "`maddpg`", "`mappo`", "`masac`", "`ppo`", "`sac`", "`set-mappo`",
        "`td3`"]  # fmt: skip
    maddpg = next(r for r in rows if r.startswith("| `maddpg`"))
    assert "| off | no | continuous |" in maddpg


def test_a_later_aid_window_replaces_the_defaults_window(tmp_path) -> None:
    # the MAPPO defaults count the bonus in episodes (150 per game); a file that gives a share
    # of training (the first third) replaces that window instead of adding a second one
    f = tmp_path / "shares.yaml"
    f.write_text("aids:\n  bonus: {share: 0.25}\n  curriculum: {episodes: 40}\n")
    s = resolve_settings(TrainArgs(algo="mappo", agents=3, hyperparams=str(f)))
    assert (s.aids.bonus.share, s.aids.bonus.episodes) == (0.25, None)
    assert s.aids.bonus.deliver == 1.0  # the rest of the defaults' bonus is kept
    assert (s.aids.curriculum.share, s.aids.curriculum.episodes) == (None, 40)
    # and a --set of episodes over a share-based file does the same
    s = resolve_settings(TrainArgs(algo="mappo", agents=3, hyperparams=str(f),
                                   overrides=["aids.bonus.episodes=10"]))  # fmt: skip
    assert (s.aids.bonus.share, s.aids.bonus.episodes) == (None, 10)
