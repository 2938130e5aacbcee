"""The training aids (SPEC.md, "Training aids") on hand-made states.

Every expected bonus is derived in the comments from SPEC.md's link rule (isotropic, no jammer:
a link holds when the distance is <= R_com = 1) and the message's one hop per step.
"""

import numpy as np
import pytest

from relay_gym.core.budget import BUDGET_TABLE
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict, sample_initial_states
from relay_gym.training.aids import (
    AidedEngine,
    Curriculum,
    ExchangeBonus,
    TrainingAids,
    link_table,
)
from tests.helpers import GAMMA, table_budget_by_hand

CONFIG = RelayConfig(n_agents=3)


def _chain_engine(engine_cls=RelayEngine, **kw):
    # R = 3: sender (0, 0), receiver (3, 0). Drones on the axis at x = 0.5, 1.4, 2.3.
    # step 1: d0 hears the sender (0.5 <= 1); d1 (1.4 from s) does not; no drone held before.
    # step 2: d1 hears d0 (0.9). step 3: d2 hears d1 (0.9; d0 is 1.8 away).
    # step 4: d2 (0.7 from r) delivers; d1 is 1.6 from r.
    state = {"R": 3.0, "agent_pos": [[0.5, 0.0], [1.4, 0.0], [2.3, 0.0]]}
    engine = engine_cls(CONFIG, 1, **kw)
    engine.reset(initial_state_from_dict(CONFIG, state))
    return engine


def _stay():
    return np.zeros((1, 3, 2))


def test_chain_bonus_by_hand():
    bonus = ExchangeBonus()
    engine = _chain_engine()
    got = []
    for _ in range(4):
        before = engine.holds.copy()
        result = engine.step(_stay())
        got.append(bonus.drone_bonus(engine, before, result.terminated, progress=0.0)[0])
    expected = [
        [0.25, 0.0, 0.0],  # d0 receives from the sender base: no passer bonus
        [0.25, 0.25, 0.0],  # d0 passed, d1 received
        [0.0, 0.25, 0.25],  # d1 passed, d2 received
        [0.0, 0.0, 1.0],  # d2 delivers
    ]
    np.testing.assert_allclose(np.array(got), expected)
    assert engine.w[0] == 1


def test_passer_is_the_strongest_link_and_base_pays_no_passer():
    # d0 at (0.3, 0) and d1 at (0.8, 0) both hear the sender at step 1 (+0.25 each).
    # d2 at (1.2, 0): 1.2 from s, 0.9 from d0, 0.4 from d1 -> step 2: d1 (largest SINR,
    # 1/0.16 vs 1/0.81) is the passer, d0 gets nothing.
    cfg = CONFIG
    state = {"R": 5.0, "agent_pos": [[0.3, 0.0], [0.8, 0.0], [1.2, 0.0]]}
    engine = RelayEngine(cfg, 1)
    engine.reset(initial_state_from_dict(cfg, state))
    bonus = ExchangeBonus(receive=1.0, passed=10.0, deliver=100.0)
    out = []
    for _ in range(2):
        before = engine.holds.copy()
        r = engine.step(_stay())
        out.append(bonus.drone_bonus(engine, before, r.terminated, 0.0)[0])
    np.testing.assert_allclose(out, [[1.0, 1.0, 0.0], [0.0, 10.0, 1.0]])

    # The sender base wins over a holder: d0 at (0.3, 0) holds after step 1; d2 moves at step 2
    # from (0, 1.1) (1.1 from s: out of range) to (0, 0.9): 0.9 from s, 0.949 from d0 -> the
    # base is the stronger link, so only d2's receive bonus is paid.
    state = {"R": 5.0, "agent_pos": [[0.3, 0.0], [4.0, 3.0], [0.0, 1.1]]}
    engine.reset(initial_state_from_dict(cfg, state))
    before = engine.holds.copy()
    r = engine.step(_stay())
    np.testing.assert_allclose(bonus.drone_bonus(engine, before, r.terminated, 0.0)[0], [1, 0, 0])
    move = _stay()
    move[0, 2] = [0.0, -0.2]
    before = engine.holds.copy()
    r = engine.step(move)
    np.testing.assert_allclose(bonus.drone_bonus(engine, before, r.terminated, 0.0)[0], [0, 0, 1])


def test_aided_engine_pays_before_share_never_after_and_keeps_v():
    # The chain game delivers at step 4 with zero cost: V = gamma^4 budget(3; 3).
    budget = table_budget_by_hand(3.0, *BUDGET_TABLE[3])
    aids = TrainingAids(bonus=ExchangeBonus(share=1 / 3))
    on = _chain_engine(AidedEngine, aids=aids)
    on.progress = 0.3  # < 1/3: paid
    rewards_on = [float(on.step(_stay()).reward[0]) for _ in range(4)]
    assert rewards_on == pytest.approx([0.25, 0.5, 0.5, 1.0 + GAMMA * budget])
    assert on.last_game_reward[0] == pytest.approx(GAMMA * budget)
    off = _chain_engine(AidedEngine, aids=aids)
    off.progress = 1 / 3  # = share: not paid
    rewards_off = [float(off.step(_stay()).reward[0]) for _ in range(4)]
    assert rewards_off == pytest.approx([0.0, 0.0, 0.0, GAMMA * budget])
    for e in (on, off):
        m = e.episode_metrics()
        assert m["V"][0] == pytest.approx(GAMMA**4 * budget)
        assert m["T_del"][0] == 4 and bool(m["success"][0])


def test_link_table_matches_the_engine_on_random_games():
    for cfg in (RelayConfig(n_agents=4), RelayConfig(n_agents=4, directional=True, jammer=True)):
        rng = np.random.default_rng(3)
        engine = RelayEngine(cfg, 200)
        engine.reset(sample_initial_states(cfg, 200, rng))
        for _ in range(15):
            before = engine.holds.copy()
            act = rng.uniform(-0.2, 0.2, (200, 4, 2))
            active = engine.active.copy()
            engine.step(act, rng.uniform(-0.4, 0.4, (200, 4)) if cfg.directional else None)
            _, ok = link_table(engine)
            sending = np.concatenate([np.ones((200, 1), bool), before], axis=1)
            heard = (ok & sending[:, :, None]).any(axis=1)[:, :4] & active[:, None]
            np.testing.assert_array_equal(engine.holds, before | heard)


def test_curriculum_band_starts_narrow_widens_then_plain():
    cur = Curriculum(share=0.5, start=0.5, end=2.0)
    assert cur.width(0.0) == 0.5 and cur.width(0.25) == pytest.approx(1.25)
    assert cur.width(0.5) == 2.0 and cur.width(1.0) == 2.0
    rng = np.random.default_rng(0)
    s0 = cur.sample(CONFIG, 3000, rng, 0.0)
    rho = 0.6 * s0.R[:, None]
    y, x = s0.agent_pos[..., 1], s0.agent_pos[..., 0] - 0.5 * s0.R[:, None]
    assert (np.abs(y) <= 0.25 * rho + 1e-12).all()  # h/2 = rho/4 at the start
    assert (np.hypot(x, y) <= rho + 1e-12).all()  # still inside B(p_c, rho)
    assert (np.abs(y) > 0.2 * rho).any()  # the band is filled, not a line
    s1 = cur.sample(CONFIG, 3000, rng, 0.25)
    y1 = np.abs(s1.agent_pos[..., 1]) / (0.6 * s1.R[:, None])
    assert y1.max() <= 0.625 + 1e-12 and y1.max() > 0.5  # h/2 = 0.625 rho
    # after the share: exactly the plain distribution (same generator state, same draws)
    plain = sample_initial_states(CONFIG, 50, np.random.default_rng(9))
    after = cur.sample(CONFIG, 50, np.random.default_rng(9), 0.5)
    np.testing.assert_array_equal(plain.agent_pos, after.agent_pos)


def test_aided_engine_curriculum_keeps_r_and_bad_values_are_refused():
    aids = TrainingAids(curriculum=Curriculum(share=0.5))
    engine = AidedEngine(CONFIG, 500, aids, seed=1)
    states = sample_initial_states(CONFIG, 500, np.random.default_rng(2))
    engine.reset(states)
    np.testing.assert_array_equal(engine.R, states.R)
    assert (np.abs(engine.pos[..., 1]) <= 0.15 * engine.R[:, None] + 1e-12).all()
    with pytest.raises(ValueError, match="progress"):
        engine.progress = 1.5
    with pytest.raises(ValueError, match="share"):
        ExchangeBonus(share=2.0)
    with pytest.raises(ValueError, match="unknown keys"):
        TrainingAids.from_dict({"bonsu": True})
    assert TrainingAids.from_dict({"bonus": True, "curriculum": {"share": 0.2}}).as_dict() == {
        "bonus": {
            "receive": 0.25,
            "passed": 0.25,
            "deliver": 1.0,
            "share": 1 / 3,
            "episodes": None,
            "credit": "team",
        },
        "curriculum": {"share": 0.2, "episodes": None, "start": 0.5, "end": 2.0},
    }


def test_training_vec_env_pays_bonus_in_reward_but_records_the_true_game():
    # The chain game of _chain_engine in the slot view: team rewards 0.25, 0.5, 0.5 and
    # 1 + gamma budget (SPEC.md's bonus summed over the drones), every slot the same; the episode
    # record keeps the game's V = gamma^4 budget(3; 3) and success, given once, in slot 0.
    from relay_gym.training.envs import training_vec_env

    budget = table_budget_by_hand(3.0, *BUDGET_TABLE[3])
    env = training_vec_env("slot", 1, CONFIG, action_type="discrete",
                           aids=TrainingAids(bonus=ExchangeBonus()), seed=0)  # fmt: skip
    env.set_progress(0.0)
    env.set_options({"state": {"R": 3.0, "agent_pos": [[0.5, 0.0], [1.4, 0.0], [2.3, 0.0]]}})
    env.reset()
    rewards = []
    for _ in range(4):
        _, r, dones, infos = env.step(np.zeros(3, dtype=np.int64))  # action 0: stay
        rewards.append(r.tolist())
    expected = [0.25, 0.5, 0.5, 1.0 + GAMMA * budget]
    np.testing.assert_allclose(rewards, [[x] * 3 for x in expected], rtol=1e-6)
    assert dones.tolist() == [True] * 3
    assert infos[0]["is_success"] is True and "is_success" not in infos[1]
    assert infos[0]["episode_metrics"]["V"] == pytest.approx(GAMMA**4 * budget)
    assert infos[0]["episode"]["V"] == pytest.approx(GAMMA**4 * budget)
    assert infos[0]["episode"]["r"] == pytest.approx(sum(expected), rel=1e-6)


# ---------------------------------------------------------------------------- credit and windows
def test_drone_credit_pays_each_drone_the_game_reward_plus_its_own_bonus():
    # the chain game of test_chain_bonus_by_hand: bonuses [.25, 0, 0], [.25, .25, 0],
    # [0, .25, .25], [0, 0, 1]; the game reward is 0, 0, 0, gamma * budget(3; 3) (no cost)
    gb = GAMMA * table_budget_by_hand(3.0, *BUDGET_TABLE[3])
    aids = TrainingAids(bonus=ExchangeBonus(credit="drone"))
    engine = _chain_engine(AidedEngine, aids=aids)
    results = [engine.step(_stay()) for _ in range(4)]
    per_drone = np.array([r.drone_reward[0] for r in results])
    np.testing.assert_allclose(
        per_drone,
        [[0.25, 0, 0], [0.25, 0.25, 0], [0, 0.25, 0.25], [gb, gb, 1.0 + gb]],
        atol=1e-12,
    )
    # the team reward (a centralized learner's) is still the game reward plus all bonuses
    assert [float(r.reward[0]) for r in results] == pytest.approx([0.25, 0.5, 0.5, 1.0 + gb])
    # team credit (the default) leaves drone_reward unset: every drone gets the team reward
    team = _chain_engine(AidedEngine, aids=TrainingAids(bonus=ExchangeBonus()))
    r = team.step(_stay())
    assert r.drone_reward is None
    np.testing.assert_allclose(r.rewards_per_drone(3), [[0.25, 0.25, 0.25]])


def test_bonus_counted_in_episodes_is_paid_in_each_games_first_episodes_only():
    # episodes=2: the game's episodes 0 and 1 are paid (first step +0.25), episode 2 is not,
    # whatever the run's progress
    aids = TrainingAids(bonus=ExchangeBonus(share=None, episodes=2))
    engine = _chain_engine(AidedEngine, aids=aids)
    engine.progress = 0.99
    state = initial_state_from_dict(CONFIG, {"R": 3.0, "agent_pos": [[0.5, 0.0], [1.4, 0.0],
                                                                     [2.3, 0.0]]})  # fmt: skip
    first_step = []
    for episode in range(3):
        if episode:
            engine.reset(state)
        assert engine.episode_number[0] == episode
        first_step.append(float(engine.step(_stay()).reward[0]))
        assert engine.aid_shares()["shaping_on"] == (1.0 if episode < 2 else 0.0)
    assert first_step == pytest.approx([0.25, 0.25, 0.0])


def test_curriculum_counted_in_episodes_widens_per_game():
    # start 0.5 rho, end 2 rho over 4 episodes: episode e has width 0.5 + 1.5 e / 4
    cur = Curriculum(share=None, episodes=4, start=0.5, end=2.0)
    np.testing.assert_allclose(cur.game_widths(0.0, np.array([0, 2, 3, 4, 9])),
                               [0.5, 1.25, 1.625, np.inf, np.inf])  # fmt: skip
    # by progress (the default window): one width for every game, inf once over
    by_share = Curriculum(share=0.5)
    np.testing.assert_allclose(by_share.game_widths(0.25, np.zeros(2)), [1.25, 1.25])
    assert np.isinf(by_share.game_widths(0.5, np.zeros(1))).all()
    # an aided engine keeps the first episode's drones in the band |y| <= 0.25 rho = 0.15 R
    cfg = RelayConfig(n_agents=4)
    engine = AidedEngine(cfg, 200, TrainingAids(curriculum=cur), seed=3)
    states = sample_initial_states(cfg, 200, np.random.default_rng(8))
    engine.reset(states)
    assert (np.abs(engine.pos[..., 1]) <= 0.15 * engine.R[:, None] + 1e-12).all()
    for _ in range(4):  # episodes 1..4: from episode 4 on the plain states are kept as given
        engine.reset(states)
    np.testing.assert_array_equal(engine.pos, states.agent_pos)


@pytest.mark.parametrize(
    "cls, kwargs, match",
    [
        (ExchangeBonus, {"share": 0.3, "episodes": 10}, "not both"),
        (ExchangeBonus, {"share": None}, "episodes is needed"),
        (ExchangeBonus, {"share": None, "episodes": 0}, "episodes"),
        (ExchangeBonus, {"credit": "each"}, "credit"),
        (Curriculum, {"share": None, "episodes": 2.5}, "episodes"),
    ],
)
def test_bad_windows_and_credit_are_refused(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)
    with pytest.raises(ValueError, match=match):  # and from a settings mapping
        TrainingAids.from_dict({"bonus" if cls is ExchangeBonus else "curriculum": kwargs})


def test_slot_vec_env_gives_each_slot_its_drones_reward_under_drone_credit():
    from relay_gym.training.envs import training_vec_env

    aids = TrainingAids(bonus=ExchangeBonus(credit="drone"))
    venv = training_vec_env("slot", 1, CONFIG, action_type="continuous", aids=aids, seed=0)
    venv.reset()
    state = {"R": 3.0, "agent_pos": [[0.5, 0.0], [1.4, 0.0], [2.3, 0.0]]}
    venv.engine.reset(initial_state_from_dict(CONFIG, state))
    _, rewards, _, _ = venv.step(np.zeros((3, 2), dtype=np.float32))
    np.testing.assert_allclose(rewards, [0.25, 0.0, 0.0])  # d0 received from the sender base
