"""The evaluation harness behind ``relay-eval``: policies by name, model file or entry point,
chunked batched runs over fixed states, per-state results appended to a CSV and paired with the
baseline, summaries per (scenario, K, policy) with bootstrap intervals, the baseline fallback,
and the figures of ``relay-eval plot``.

Modules: :mod:`~relay_gym.evaluation.policies` (the registry of policy factories),
:mod:`~relay_gym.evaluation.entry_points` (``module:callable`` policies and the resolver of
``--policy`` names), :mod:`relay_gym.models` (the model formats, a layer below the harness
and the trainers),
:mod:`~relay_gym.evaluation.results` (the per-state results file and the run description),
:mod:`~relay_gym.evaluation.runner` (chunks of states played with ``relay_gym.core.rollout.rollout``
or the fallback, in a process pool when the work is large), :mod:`~relay_gym.evaluation.stats`
(statistics), :mod:`~relay_gym.evaluation.paired` (the results paired with the baseline and
their summary), :mod:`~relay_gym.evaluation.fallback`,
:mod:`~relay_gym.evaluation.summary` and :mod:`~relay_gym.evaluation.figures`.
"""
