"""The scenarios of the relay game: one record each, from which every list of scenarios comes.

A scenario is a pair of game flags (``directional`` antennas, the ``jammer``) with a name. The
scenario names (:data:`SCENARIO_NAMES`, ``RelayConfig.for_scenario``, ``RelayConfig.scenario``),
the Gymnasium IDs (:mod:`relay_gym.envs.registration`), the BenchMARL task enum and its YAML
task configs (:mod:`relay_gym.training.benchmarl_task`) and the command-line choices of
relay-train, relay-eval and relay-sweep are all read from :data:`SCENARIO_RECORDS`. Adding a
scenario is one :class:`Scenario` record here plus its rules in the game (docs/extending.md).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scenario:
    """One scenario: its name, its game flags and the names the libraries know it by."""

    name: str
    """Short name, as the command lines take it: ``"iso"``, ``"iso-jam"``, ..."""
    directional: bool
    """The drones' antennas are directional (an antenna angle per drone, 3 action components)."""
    jammer: bool
    """A jammer adds C_jam to the SINR's interference."""
    gym_id: str
    """Gymnasium ID of the centralized env with this scenario fixed."""

    @property
    def task_name(self) -> str:
        """BenchMARL's task name and the stem of its YAML config: ``"iso_jam"``."""
        return self.name.replace("-", "_")

    @property
    def enum_name(self) -> str:
        """The member name of the BenchMARL task enum: ``"ISO_JAM"``."""
        return self.task_name.upper()


#: Every scenario, in the order the tables and command lines list them.
SCENARIO_RECORDS: tuple[Scenario, ...] = (
    Scenario("iso", directional=False, jammer=False, gym_id="relay_gym/RelayIso-v0"),
    Scenario("iso-jam", directional=False, jammer=True, gym_id="relay_gym/RelayIsoJam-v0"),
    Scenario("dir", directional=True, jammer=False, gym_id="relay_gym/RelayDir-v0"),
    Scenario("dir-jam", directional=True, jammer=True, gym_id="relay_gym/RelayDirJam-v0"),
)
#: The scenario names, in :data:`SCENARIO_RECORDS`' order.
SCENARIO_NAMES: tuple[str, ...] = tuple(s.name for s in SCENARIO_RECORDS)


def scenario_record(name: str) -> Scenario:
    """The record of the scenario ``name``; ``ValueError`` naming the allowed ones."""
    for record in SCENARIO_RECORDS:
        if record.name == name:
            return record
    allowed = ", ".join(repr(s) for s in SCENARIO_NAMES)
    raise ValueError(f"scenario: got {name!r}; allowed: {allowed}")


def scenario_of(directional: bool, jammer: bool) -> Scenario:
    """The record of the scenario with these flags; ``ValueError`` when none has them."""
    for record in SCENARIO_RECORDS:
        if record.directional == bool(directional) and record.jammer == bool(jammer):
            return record
    raise ValueError(f"no scenario has directional={directional!r} and jammer={jammer!r}")
