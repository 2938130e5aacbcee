"""budget(R; K): the terminal reward on delivery (SPEC.md, "Budget").

The table is the paper's quadratic fit budget = a R^2 + b R + c for K = 1..20 (R in R_com).
The derived budget (from the project's own baseline, any K) is a fit of the same form whose
coefficients the config carries (``RelayConfig.budget_coefficients``, filled in by
:func:`relay_gym.baseline.resolve_budget`), so this module and the engine depend on numbers only.
"""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig

#: SPEC.md's table: K -> (a, b, c).
BUDGET_TABLE: dict[int, tuple[float, float, float]] = {
    1: (0.008064426708540176, 0.24227644166893686, 0.447558811375325),
    2: (0.008563631604393761, 0.2630189822526008, 0.5842598858548388),
    3: (0.00916296576633421, 0.28665157865366997, 0.9336890390584559),
    4: (0.009798427621887198, 0.3060525869549174, 1.5485362284764004),
    5: (0.010414558965496229, 0.33280010372979313, 2.382222977668543),
    6: (0.011373063174744277, 0.3470956191782513, 3.570526510127933),
    7: (0.011840565900633405, 0.38027890499105743, 4.943145118749329),
    8: (0.012999363841415444, 0.38982808982575157, 6.8011931110736885),
    9: (0.013465327379084442, 0.42848574257521205, 8.788865616040736),
    10: (0.01494447983453105, 0.42915282929532317, 11.451549205015272),
    11: (0.018874913711775392, 0.3800894623503109, 14.769723161597026),
    12: (0.02256729233586177, 0.30215278633219367, 18.96578809751417),
    13: (0.021020212870792542, 0.39590831347313477, 22.287062679089154),
    14: (0.01963670556336272, 0.4740282265646519, 26.335509196794735),
    15: (0.019843347601086254, 0.5435565864296891, 30.659411643056313),
    16: (0.02251997121811513, 0.49733681404230723, 36.81781285193063),
    17: (0.022582141229080487, 0.5837582639747344, 42.05549717904544),
    18: (0.025807313740454814, 0.5106430711113362, 49.849596894183186),
    19: (0.025702887496398666, 0.6177647395288587, 56.08267439162355),
    20: (0.029555152585173813, 0.5107002094854514, 65.83446197481952),
}


def table_budget(R: np.ndarray | float, n_agents: int) -> np.ndarray:
    """budget(R; K) from SPEC.md's table; R in R_com, K in 1..20."""
    if n_agents not in BUDGET_TABLE:
        raise ValueError(
            f"budget table: n_agents={n_agents} is not in the table (1..20); use budget='derived'"
        )
    a, b, c = BUDGET_TABLE[n_agents]
    R = np.asarray(R, dtype=np.float64)
    return a * R * R + b * R + c


def budget_values(config: RelayConfig, R: np.ndarray | float) -> np.ndarray:
    """budget(R; K) for the config's K and budget source, shape of R.

    ``budget="derived"`` needs the config's ``budget_coefficients`` (a ``ValueError`` says how to
    get them); the fit is clipped at 0 (it dips just below 0 near R = R_com for K = 1).
    """
    if config.budget == "table":
        return table_budget(R, config.n_agents)
    R = np.asarray(R, dtype=np.float64)
    if config.budget == "none":
        return np.zeros_like(R)
    if config.budget_coefficients is None:
        raise ValueError(
            "budget='derived' is not resolved into its coefficients: build the config with "
            "relay_gym.baseline.resolve_budget(config) (every env does this when it is built)"
        )
    a, b, c = config.budget_coefficients
    return np.maximum(a * R * R + b * R + c, 0.0)
