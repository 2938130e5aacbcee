"""Render modes of the PettingZoo and SB3 views: the frames of the one renderer
(relay_gym.envs.render), the same pixels as RelayEnv's for the same game."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from relay_gym import RelayEnv, game_vec_env, parallel_env, slot_vec_env

STATE = {"R": 4.0, "agent_pos": [[1.0, 0.0], [2.0, 1.0], [3.0, -1.0]]}
STATE_DIR = {**STATE, "agent_phi": [0.0, 1.0, 2.0]}


def _env_frames(config_kwargs: dict, state: dict, actions: list[np.ndarray]) -> list[np.ndarray]:
    env = RelayEnv(render_mode="rgb_array", **config_kwargs)
    env.reset(options={"state": state})
    frames = [env.render()]
    for a in actions:
        env.step(a)
        frames.append(env.render())
    env.close()
    return frames


def _actions(n: int, K: int, dim: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, (K, dim)) for _ in range(n)]


@pytest.mark.parametrize("directional", [False, True])
def test_pettingzoo_rgb_array_frames_are_relay_envs(directional: bool) -> None:
    kw = {"n_agents": 3, "directional": directional, "jammer": False}
    state = STATE_DIR if directional else STATE
    actions = _actions(4, 3, 3 if directional else 2)
    expected = _env_frames(kw, state, actions)
    env = parallel_env(render_mode="rgb_array", **kw)
    env.reset(options={"state": state})
    frames = [env.render()]
    for a in actions:
        env.step({f"drone_{k}": a[k] for k in range(3)})
        frames.append(env.render())
    env.close()
    for got, want in zip(frames, expected, strict=True):
        assert got.dtype == np.uint8 and got.ndim == 3 and got.shape[2] == 3
        np.testing.assert_array_equal(got, want)
    assert (frames[0] != frames[-1]).any()  # the drones moved
    assert env.metadata["render_modes"] == ["human", "rgb_array"]


def test_pettingzoo_render_modes_refused_and_absent() -> None:
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env(n_agents=2, render_mode="video")
    env = parallel_env(n_agents=2)
    env.reset(seed=0)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert env.render() is None


def test_pettingzoo_render_test() -> None:
    from pettingzoo.test import render_test
    from pettingzoo.utils.conversions import parallel_to_aec

    def env_fn(render_mode: str | None = None):  # noqa: ANN202
        return parallel_to_aec(parallel_env(n_agents=2, jammer=True, render_mode=render_mode))

    checked: list[tuple[int, ...]] = []

    def is_a_picture(frame: np.ndarray) -> bool:
        checked.append(frame.shape)
        return frame.ndim == 3 and int(frame.reshape(-1, 3).std(axis=0).max()) > 0  # not blank

    render_test(env_fn, custom_tests={"rgb_array": is_a_picture})
    assert checked  # the rgb_array frames reached the check, and each one drew something


def test_game_vec_env_images_are_relay_envs_frames() -> None:
    kw = {"n_agents": 3, "directional": False, "jammer": False}
    actions = _actions(3, 3, 2, seed=1)
    expected = _env_frames(kw, STATE, actions)
    venv = game_vec_env(2, render_mode="rgb_array", **kw)
    venv.set_options({"state": STATE})
    venv.reset()
    images = venv.get_images()
    assert len(images) == venv.num_envs == 2
    np.testing.assert_array_equal(images[0], expected[0])
    np.testing.assert_array_equal(images[1], expected[0])  # both games start from STATE
    for a in actions:
        venv.step(np.stack([a, a]))
    np.testing.assert_array_equal(venv.get_images()[0], expected[-1])
    tiled = venv.render()
    assert tiled.dtype == np.uint8 and tiled.shape[2] == 3
    assert tiled.shape[0] * tiled.shape[1] >= 2 * expected[0].shape[0] * expected[0].shape[1]


def test_slot_vec_env_images_one_per_slot_with_its_drone_ringed() -> None:
    venv = slot_vec_env(2, n_agents=3, action_type="discrete", render_mode="rgb_array", seed=0)
    venv.reset()
    for _ in range(5):  # trails restart when a game ends (autoreset): no error either way
        venv.step(np.array([venv.action_space.sample() for _ in range(venv.num_envs)]))
    images = venv.get_images()
    assert len(images) == venv.num_envs == 6
    assert all(im.dtype == np.uint8 and im.shape == images[0].shape for im in images)
    assert (images[0] != images[1]).any()  # the same game, another drone ringed
    assert (images[0] != images[3]).any()  # another game
    assert venv.metadata["render_fps"] == 8


def test_vec_envs_without_render_mode_give_none_and_refuse_human() -> None:
    venv = slot_vec_env(1, n_agents=2)
    venv.reset()
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert venv.get_images() == [None, None]
    with pytest.raises(ValueError, match="render_mode"):
        slot_vec_env(1, n_agents=2, render_mode="human")
    with pytest.raises(ValueError, match="render_mode"):
        game_vec_env(1, n_agents=2, render_mode="human")


def test_vector_env_rgb_array_gives_one_frame_per_game_as_relay_env_draws_it() -> None:
    from relay_gym import RelayVectorEnv

    kw = {"n_agents": 3, "directional": False, "jammer": False}
    actions = _actions(3, 3, 2, seed=4)
    expected = _env_frames(kw, STATE, actions)
    venv = RelayVectorEnv(2, render_mode="rgb_array", **kw)
    venv.reset(options={"state": STATE})  # both games start from STATE
    frames = [venv.render()]
    for a in actions:
        venv.step(np.stack([a, a]))
        frames.append(venv.render())
    venv.close()
    for got, want in zip(frames, expected, strict=True):
        assert isinstance(got, tuple) and len(got) == 2
        for frame in got:
            np.testing.assert_array_equal(frame, want)
    assert venv.metadata["render_modes"] == ["rgb_array"]
    with pytest.raises(ValueError, match="render_mode"):
        RelayVectorEnv(1, render_mode="human", n_agents=2)
    plain = RelayVectorEnv(1, n_agents=2)
    plain.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert plain.render() is None
