"""The game's parameters: one frozen, validated dataclass (SPEC.md, "Units and parameters").

All lengths are in units of R_com, angles in radians, one step is one unit of time.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

from relay_gym.core.scenarios import SCENARIO_RECORDS, scenario_of

#: Budget sources: SPEC.md's quadratic table (the paper's numbers), the project's own baseline, or
#: "none" (budget 0: the dimensioning runs that derive the budget, and cost-only studies).
BUDGET_SOURCES = ("table", "derived", "none")
#: Largest K for budget="derived": its fit plays the baseline from x#, whose planner holds K x K
#: arrays for every R of the fit, so a far larger K exhausts the memory instead of failing clearly
#: (measured on the shared 2-core machine: K = 20 in 1.0 s, K = 40 in 7.4 s, growing about as K^3).
MAX_DERIVED_AGENTS = 100
ACTION_TYPES = ("continuous", "discrete")


def _fail(field: str, given: object, allowed: str) -> None:
    raise ValueError(f"RelayConfig.{field}: got {given!r}; allowed: {allowed}")


@dataclass(frozen=True)
class RelayConfig:
    """Every parameter of the relay game.

    Construct it with keyword arguments; every field is checked in ``__post_init__`` and a
    ``ValueError`` names the field, the value given and the allowed range.
    """

    n_agents: int = 3
    """K, the number of drones (integer >= 1)."""
    directional: bool = False
    """Drones transmit through an L-element array (C_dir = 1) instead of isotropically."""
    jammer: bool = False
    """One jammer is present (C_jam = ``jammer_strength``), else C_jam = 0."""
    r_com: float = 1.0
    """Isotropic, jammer-free communication range (length unit); > 0."""
    sigma_p: float = 0.2
    """Largest displacement of a drone per step, in R_com; > 0."""
    sigma_phi: float = math.pi / 8
    """Largest antenna turn per step, in radians; > 0."""
    c_pos: float = 0.5
    """Weight of the motion cost c_pos * |dp|^2; >= 0."""
    c_phi: float = 0.1
    """Weight of the steering cost c_phi * dphi^2; >= 0."""
    gamma: float = 0.99
    """Discount factor, in (0, 1]."""
    sinr_threshold: float = 1.0
    """SINR_0, the link threshold; > 0."""
    n_elements: int = 2
    """L, the number of array elements of a directional drone (integer >= 1)."""
    jammer_strength: float = 3.0
    """C_jam when the jammer is on; >= 0."""
    sigma_j: float = 0.1
    """Jammer speed: length of its displacement per step, in R_com; >= 0."""
    horizon_factor: float = 1.5
    """C_time of T_max: 1.5 for evaluation (the default), 1.0 for training; > 0."""
    budget: str = "table"
    """Where budget(R; K) comes from: "table" (SPEC.md, K <= 20), "derived" or "none" (0)."""
    budget_coefficients: tuple[float, float, float] | None = None
    """budget="derived" only: its fit (a, b, c), budget = max(a R^2 + b R + c, 0). Filled in by
    :func:`relay_gym.baseline.resolve_budget` (which every view calls when it is built) before
    any engine is made, so the engine depends on numbers only; None until then."""
    noise_pos: float = 0.0
    """Std of Gaussian noise added to each position coordinate after a move (0 = deterministic)."""
    noise_phi: float = 0.0
    """Std of Gaussian noise added to each antenna orientation after a turn (0 = deterministic)."""

    def __post_init__(self) -> None:
        for name in ("n_agents", "n_elements"):  # numpy integers are integers
            value = getattr(self, name)
            if isinstance(value, numbers.Integral) and not isinstance(value, bool):
                object.__setattr__(self, name, int(value))
        k = self.n_agents
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            _fail("n_agents", k, "an integer >= 1")
        for name in ("directional", "jammer"):
            if not isinstance(getattr(self, name), bool):
                _fail(name, getattr(self, name), "True or False")
        for name in ("r_com", "sigma_p", "sigma_phi", "sinr_threshold", "horizon_factor"):
            self._check_real(name, lower=0.0, strict=True)
        for name in ("c_pos", "c_phi", "jammer_strength", "sigma_j", "noise_pos", "noise_phi"):
            self._check_real(name, lower=0.0, strict=False)
        self._check_real("gamma", lower=0.0, strict=True)
        if self.gamma > 1.0:
            _fail("gamma", self.gamma, "a number in (0, 1]")
        n = self.n_elements
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            _fail("n_elements", n, "an integer >= 1")
        if self.budget not in BUDGET_SOURCES:
            _fail("budget", self.budget, " or ".join(repr(s) for s in BUDGET_SOURCES))
        self._check_budget_coefficients()
        if self.budget == "table" and k > 20:
            _fail(
                "budget",
                self.budget,
                f"'table' covers n_agents <= 20 only (n_agents={k}); use budget='derived'",
            )
        if self.budget == "derived" and k > MAX_DERIVED_AGENTS:
            _fail(
                "budget",
                self.budget,
                f"'derived' is supported for n_agents <= {MAX_DERIVED_AGENTS} (n_agents={k}): "
                "it plays the baseline, whose planner holds K x K arrays; use budget='none' or "
                "fewer agents",
            )

    def _check_budget_coefficients(self) -> None:
        coef = self.budget_coefficients
        if coef is None:
            return
        if self.budget != "derived":
            _fail("budget_coefficients", coef, "None unless budget='derived'")
        ok = isinstance(coef, (tuple, list)) and len(coef) == 3
        ok = ok and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)
            for c in coef
        )
        if not ok:
            _fail("budget_coefficients", coef, "None or three finite numbers (a, b, c)")
        object.__setattr__(self, "budget_coefficients", tuple(float(c) for c in coef))

    def _check_real(self, name: str, lower: float, strict: bool) -> None:
        value = getattr(self, name)
        rel = ">" if strict else ">="
        ok = (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        )
        if ok:
            ok = value > lower if strict else value >= lower
        if not ok:
            _fail(name, value, f"a finite number {rel} {lower:g}")

    @classmethod
    def for_scenario(cls, scenario: str, n_agents: int = 3, **overrides: object) -> RelayConfig:
        """The config of a named scenario ("iso", "iso-jam", "dir", "dir-jam") with K drones.

        ``overrides`` are any other fields; ``directional`` or ``jammer`` among them must agree
        with the scenario (a ``ValueError`` names the conflict).
        """
        if scenario not in SCENARIOS:
            allowed = ", ".join(repr(s) for s in SCENARIOS)
            raise ValueError(f"scenario: got {scenario!r}; allowed: {allowed}")
        directional, jammer = SCENARIOS[scenario]
        for name, value in (("directional", directional), ("jammer", jammer)):
            if name in overrides and overrides[name] != value:
                raise ValueError(
                    f"{name}={overrides[name]!r} conflicts with scenario {scenario!r} "
                    f"({name}={value}); drop it or pick another scenario"
                )
        overrides.update(directional=directional, jammer=jammer)
        return cls(n_agents=n_agents, **overrides)  # type: ignore[arg-type]

    @property
    def c_jam(self) -> float:
        """C_jam of the SINR: ``jammer_strength`` with the jammer on, else 0."""
        return self.jammer_strength if self.jammer else 0.0

    @property
    def action_dim(self) -> int:
        """Continuous action components per drone: 2 (dp) or 3 (dp, dphi) when directional."""
        return 3 if self.directional else 2

    @property
    def scenario(self) -> str:
        """Short scenario name: "iso", "iso-jam", "dir" or "dir-jam"."""
        return scenario_of(self.directional, self.jammer).name

    @property
    def max_steps(self) -> int:
        """T_max = ceil(C_time * ((1.1 R_max + 2 R_com) / sigma_p + K)), R_max = (K + 4) R_com."""
        return horizon(self.n_agents, self.r_com, self.sigma_p, self.horizon_factor)


def horizon(n_agents: int, r_com: float, sigma_p: float, horizon_factor: float) -> int:
    """T_max of SPEC.md ("Horizon"), in steps.

    The argument of ceil is rounded to 9 decimals first, so that a value that is an integer in
    exact arithmetic (K = 2: 45) is not pushed up by floating-point error.
    """
    r_max = (n_agents + 4) * r_com
    raw = horizon_factor * ((1.1 * r_max + 2 * r_com) / sigma_p + n_agents)
    return int(math.ceil(round(raw, 9)))


SCENARIOS: dict[str, tuple[bool, bool]] = {
    s.name: (s.directional, s.jammer) for s in SCENARIO_RECORDS
}
"""Scenario name -> (directional, jammer) of :data:`~relay_gym.core.scenarios.SCENARIO_RECORDS`."""


def config_field_names() -> tuple[str, ...]:
    """Names of all RelayConfig fields (the game parameters an env accepts as kwargs)."""
    return tuple(f.name for f in fields(RelayConfig))
