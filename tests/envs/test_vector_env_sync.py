"""The native vector env is step for step Gymnasium's SyncVectorEnv over RelayEnv (issue 9, item 5).

Both are stepped side by side with the same actions, seeds and resets; every output must be equal:
observations, rewards, terminated, truncated and the whole info dict (keys, masks, dtypes and
values), in both autoreset modes, with and without transition noise. SyncVectorEnv is the
reference: game i is a RelayEnv of its own, seeded seed + i, with its own generator for its initial
states and its noise.
"""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

from relay_gym import RelayEnv
from relay_gym.envs.vector_env import AUTORESET_MODES, RelayVectorEnv


def assert_same(a, b, where="") -> None:
    """Equal structure, dtypes and values (NaN equal to NaN; object arrays element by element)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
        return
    if isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.dtype == object and a.shape == b.shape, where
        for j, (x, y) in enumerate(zip(a, b, strict=True)):
            assert (x is None) == (y is None), f"{where}[{j}]"
            if x is not None:
                assert_same(x, y, f"{where}[{j}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert (a.dtype, a.shape) == (b.dtype, b.shape), where
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"{where}: {a} vs {b}"


def _pair(n: int, mode: str, game: dict) -> tuple[RelayVectorEnv, SyncVectorEnv]:
    native = RelayVectorEnv(num_envs=n, autoreset_mode=mode, **game)
    sync = SyncVectorEnv([lambda: RelayEnv(**game) for _ in range(n)],
                         autoreset_mode=AUTORESET_MODES[mode])  # fmt: skip
    return native, sync


GAMES = {
    "iso": {"n_agents": 2, "horizon_factor": 0.4},
    "iso-noise": {"n_agents": 2, "horizon_factor": 0.4, "noise_pos": 0.05},
    "dir-jam-noise": {
        "n_agents": 2,
        "directional": True,
        "jammer": True,
        "horizon_factor": 0.4,
        "noise_pos": 0.05,
        "noise_phi": 0.1,
    },  # fmt: skip
}


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
@pytest.mark.parametrize("game", list(GAMES))
def test_native_vector_env_equals_sync_vector_env(mode, game):
    n = 4
    native, sync = _pair(n, mode, GAMES[game])
    for out_native, out_sync in zip(native.reset(seed=11), sync.reset(seed=11), strict=True):
        assert_same(out_native, out_sync, "reset")
    rng = np.random.default_rng(1)
    ends = 0
    shape = native.action_space.shape
    for t in range(90):
        # mostly towards the receiver (deliveries) with spread (truncations at T_max = 18)
        actions = rng.uniform(-1, 1, size=shape)
        actions[..., 0] = rng.uniform(-0.2, 1.0, size=shape[:-1])
        if t == 40:  # a partial reset with a seed: only the masked games are reseeded
            mask = np.array([False, True, False, True])
            got = native.reset(seed=50, options={"reset_mask": mask.copy()})
            want = sync.reset(seed=50, options={"reset_mask": mask.copy()})
            for a, b in zip(got, want, strict=True):
                assert_same(a, b, f"partial reset at {t}")
        got = native.step(actions.copy())
        want = sync.step(actions.copy())
        for name, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), got, want,
                              strict=True):  # fmt: skip
            assert_same(a, b, f"step {t} {name}")
        ends += int((got[2] | got[3]).sum())
    assert ends >= 8  # both kinds of ends and many autoresets were compared


def test_noise_without_a_seed_steps():
    """Unseeded, the noise still draws: each game's drones leave the noise-free positions of the
    same state and actions, by a displacement whose size is that of N(0, 0.05) per axis."""
    noisy = RelayVectorEnv(num_envs=2, n_agents=2, noise_pos=0.05)
    clean = RelayVectorEnv(num_envs=2, n_agents=2)
    noisy.reset()
    clean.reset()
    clean.engine.pos[:] = noisy.engine.pos
    clean.engine.phi[:] = noisy.engine.phi
    actions = np.zeros(noisy.action_space.shape)
    noisy.step(actions)
    clean.step(actions)
    shift = noisy.engine.pos - clean.engine.pos  # (2 games, 2 drones, 2 axes)
    assert np.all(shift != 0.0)
    assert np.all(np.abs(shift) < 6 * 0.05)  # a draw beyond 6 sigma has probability 2e-9


@pytest.mark.parametrize(
    "seed, match",
    [(2.5, "seed"), ([1.5] * 3, "seed"), ([1, 2], "3"), (-1, "seed"), ("7", "seed")],
)
def test_a_bad_seed_is_refused_before_any_game_is_reseeded(seed, match):
    venv = RelayVectorEnv(num_envs=3, n_agents=2)
    first, _ = venv.reset(seed=4)
    with pytest.raises(ValueError, match=match):
        venv.reset(seed=seed)
    again = RelayVectorEnv(num_envs=3, n_agents=2)
    again.reset(seed=4)
    # the generators were not touched: the next draws are those of an env that was never refused
    assert np.array_equal(venv.reset()[0], again.reset()[0])


def test_an_all_false_reset_mask_is_a_clear_error():
    venv = RelayVectorEnv(num_envs=3, n_agents=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="reset_mask.*at least one"):
        venv.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
