"""Learning curves of relay-train run folders: now :mod:`relay_gym.evaluation.learning_curves`
(the harness's side reads run folders' files; this name stays for existing imports)."""

from relay_gym.evaluation.learning_curves import (  # noqa: F401 - re-exported
    CURVE_TAGS,
    Curve,
    plot_learning_curves,
    read_curves,
    slots_per_game_step,
)
