"""Environment adapters over :class:`relay_gym.core.engine.RelayEngine`.

:mod:`~relay_gym.envs.env` (``RelayEnv``, Gymnasium), :mod:`~relay_gym.envs.vector_env`
(``RelayVectorEnv``), :mod:`~relay_gym.envs.registration` (the ``gymnasium.make`` IDs),
:mod:`~relay_gym.envs.pettingzoo_env` (``parallel_env``), :mod:`~relay_gym.envs.sb3_vec_env`
(``slot_vec_env``, ``game_vec_env``), :mod:`~relay_gym.envs.torchrl_env` (``RelayTorchEnv``,
a native batched TorchRL env), :mod:`~relay_gym.envs.render` (pictures) and
:mod:`~relay_gym.envs.view_config` (the keyword convention shared by every view). None of them
repeats a rule of the game.
"""
