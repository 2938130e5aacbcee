"""The evaluation harness behind ``relay-eval``: policies by name, chunked batched runs over
fixed states, per-state results appended to a CSV, and summaries per (scenario, K, policy).

Modules: :mod:`~relay_gym.evaluation.policies` (the registry of policy factories),
:mod:`~relay_gym.evaluation.results` (the per-state results file and the run description),
:mod:`~relay_gym.evaluation.runner` (chunks of states played with ``relay_gym.rollout.rollout``,
in a process pool when the work is large) and :mod:`~relay_gym.evaluation.summary`.
"""
