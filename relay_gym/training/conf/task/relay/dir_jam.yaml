# BenchMARL task relay/dir_jam: the relay game, scenario "dir-jam" (relay_gym.training.benchmarl_task).
scenario: dir-jam
# K, the number of drones (any K >= 1).
n_agents: 3
# C_time of T_max: the game trains at 1.0 (evaluation uses 1.5).
horizon_factor: 1.0
# The drones' observation: "local" (the paper's MAPPO view) or "maddpg" (the paper's MADDPG view).
observation: local
# Training aids (relay_gym.training.aids): {bonus: {...} | true | null, curriculum: ... | null}.
aids:
  bonus: null
  curriculum: null
