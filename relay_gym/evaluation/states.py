"""Evaluation states: seeded samples, the fixed evaluation sets, and state files (CSV).

:func:`sample_states` draws n initial states from an integer seed (or a sequence of integers)
with ``sample_initial_states(config, n, np.random.default_rng(seed))`` (draw order:
:mod:`relay_gym.core.initial_states`).

*The fixed evaluation sets* (the paper's 10,000 fixed states per K). The states of K under a seed
``s`` (default :data:`EVAL_BASE_SEED`) are an endless sequence of blocks of
:data:`EVAL_BLOCK_SIZE` = 10,000: block ``b`` is ``sample_states(config, 10000, [s, K, b])``;
:func:`evaluation_states` returns its first n states, indices 0..n-1. So the fixed set of K is
block 0 of the default seed; a smaller n is a prefix of it and a larger n extends it unchanged;
the set of one K does not depend on which other K are requested (K is part of the seed). numpy's
``SeedSequence`` and ``PCG64`` streams are fixed across platforms and versions, so ``R`` is the
same everywhere; positions and the jammer's velocity go through ``sqrt``, ``cos`` and ``sin``
and are equal across machines within a few ulps, not bit for bit. The states depend on the
config only through K, ``r_com`` and ``sigma_j`` (not the scenario); they take milliseconds to
make and are not cached (:func:`save_states` writes them when a file is wanted).

*State files.* :func:`load_states` reads two CSV formats, detected from the header:

* relay-gym's (:func:`save_states`, :func:`relay_gym_header`): ``idx,K,R,agent1_x,agent1_y,
  agent1_phi,...,agentK_phi,jammer_x,jammer_y,jammer_dx,jammer_dy``: ``idx`` a unique integer
  >= 0 (the key of the results), ``K`` the same on every line and equal to the number of agent
  triplets, the bases at (0, 0) and (R, 0), angles in radians in [0, 2 pi), the jammer's
  displacement per step, lengths in R_com; floats in ``repr``, so save and load are exact;
* the public reference code's (:func:`reference_header`, e.g. ``states_K3_first500.csv``):
  ``idx,R,Rcom,Ra,p_tx_x,p_tx_y,p_rx_x,p_rx_y,jammer_*,agent*,sigma,beta,seed,K``; ``p_tx`` and
  ``p_rx`` must be (0, 0) and (R, 0); ``Ra`` (0.6 R) and ``seed`` are not used; ``Rcom``,
  ``sigma`` and ``beta`` come back as ``r_com``, ``sigma_j``, ``gamma`` in
  :attr:`StateFile.params`.

A wrong header or field count, a ``K`` that disagrees with the agent columns, or values that are
not finite numbers are refused with a ``ValueError`` naming the file and the problem; what
depends on the game (a jammer in its area C and no faster than sigma_j, jammed scenarios only)
is checked per game by :func:`check_state_file`, naming the state's idx.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import (
    InitialStates,
    check_initial_states,
    sample_initial_states,
)

#: Base seed of the fixed evaluation sets (block b of K comes from default_rng([seed, K, b])).
EVAL_BASE_SEED = 20250101
#: States per block of the evaluation sequence; block 0 is the paper-style fixed set of 10,000.
EVAL_BLOCK_SIZE = 10_000
#: The size of the fixed evaluation set per K.
EVAL_SET_SIZE = EVAL_BLOCK_SIZE

FORMAT_RELAY_GYM = "relay-gym"
FORMAT_REFERENCE = "reference"

_JAMMER_COLUMNS = ["jammer_x", "jammer_y", "jammer_dx", "jammer_dy"]
_REFERENCE_HEAD = ["idx", "R", "Rcom", "Ra", "p_tx_x", "p_tx_y", "p_rx_x", "p_rx_y"]
_REFERENCE_TAIL = ["sigma", "beta", "seed", "K"]


def _agent_columns(n_agents: int) -> list[str]:
    return [f"agent{k}_{c}" for k in range(1, n_agents + 1) for c in ("x", "y", "phi")]


def relay_gym_header(n_agents: int) -> list[str]:
    """Column names of the relay-gym state format for K = ``n_agents``."""
    return ["idx", "K", "R"] + _agent_columns(n_agents) + _JAMMER_COLUMNS


def reference_header(n_agents: int) -> list[str]:
    """Column names of the reference code's state format for K = ``n_agents``."""
    return _REFERENCE_HEAD + _JAMMER_COLUMNS + _agent_columns(n_agents) + _REFERENCE_TAIL


# ---------------------------------------------------------------------------- sampling
def sample_states(config: RelayConfig, n: int, seed: int | Sequence[int]) -> InitialStates:
    """n initial states of ``config``'s game from ``np.random.default_rng(seed)``."""
    return sample_initial_states(config, n, np.random.default_rng(seed))


def evaluation_states(
    config: RelayConfig, n: int = EVAL_SET_SIZE, seed: int = EVAL_BASE_SEED
) -> tuple[np.ndarray, InitialStates]:
    """The first ``n`` states of the evaluation sequence of (``seed``, K), and their indices.

    Returns ``(idx, states)`` with ``idx = arange(n)``. With the default seed and n = 10,000 this
    is the fixed evaluation set of K = ``config.n_agents`` (see the module docstring).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"evaluation_states: n must be an integer >= 1, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"evaluation_states: seed must be an integer >= 0, got {seed!r}")
    K = config.n_agents
    n_blocks = -(-int(n) // EVAL_BLOCK_SIZE)
    blocks = [sample_states(config, EVAL_BLOCK_SIZE, [int(seed), K, b]) for b in range(n_blocks)]
    states = blocks[0] if n_blocks == 1 else InitialStates.concatenate(blocks)
    return np.arange(n, dtype=np.int64), states.subset(slice(0, n))


# ---------------------------------------------------------------------------- files
@dataclass(frozen=True)
class StateFile:
    """States read from a file: the states, their indices, K, the format and game parameters."""

    states: InitialStates
    idx: np.ndarray  # (n,) int64, unique
    n_agents: int
    format: str  # FORMAT_RELAY_GYM or FORMAT_REFERENCE
    params: dict[str, float] = field(default_factory=dict)  # RelayConfig fields the file fixes


def save_states(
    path: str | os.PathLike, states: InitialStates, idx: np.ndarray | None = None
) -> None:
    """Write ``states`` to ``path`` in the relay-gym format (indices ``idx``, default 0..n-1)."""
    n, K = len(states), states.n_agents
    idx = np.arange(n, dtype=np.int64) if idx is None else np.asarray(idx)
    if idx.shape != (n,) or not np.issubdtype(idx.dtype, np.integer):
        raise ValueError(
            f"save_states: idx must be {n} integers, got shape {idx.shape}, {idx.dtype}"
        )
    if np.unique(idx).shape[0] != n or (n and idx.min() < 0):
        raise ValueError("save_states: idx must be unique non-negative integers")
    per_agent = np.concatenate([states.agent_pos, states.agent_phi[..., None]], axis=-1).reshape(
        n, 3 * K
    )  # (n, 3K): x, y, phi per agent
    floats = np.column_stack([states.R, per_agent, states.jammer_pos, states.jammer_vel])
    with open(path, "w", newline="") as fh:
        fh.write(",".join(relay_gym_header(K)) + "\n")
        for i, row in zip(idx.tolist(), floats.tolist(), strict=True):
            fh.write(f"{i},{K}," + ",".join(map(repr, row)) + "\n")


def load_states(path: str | os.PathLike) -> StateFile:
    """Read a state file of either format (detected from the header); see the module docstring."""
    path = Path(path)
    try:
        with open(path, newline="") as fh:
            header = next(csv.reader(fh), None)
    except OSError as exc:
        raise ValueError(f"state file {str(path)!r}: cannot be read ({exc})") from None
    if not header:
        raise ValueError(f"state file {str(path)!r}: empty file; expected a CSV header line")
    header = [h.strip() for h in header]
    kind = _detect_format(path, header)
    n_agents = _agents_in_header(path, header, kind)
    data = _read_numbers(path, len(header))
    col = {name: j for j, name in enumerate(header)}
    idx = _integer_column(path, data[:, col["idx"]], "idx")
    if idx.min() < 0 or np.unique(idx).shape[0] != idx.shape[0]:
        raise ValueError(f"state file {str(path)!r}: column 'idx' must hold unique integers >= 0")
    k_col = _integer_column(path, data[:, col["K"]], "K")
    if np.any(k_col != n_agents):
        bad = sorted(set(k_col.tolist()) - {n_agents})
        raise ValueError(
            f"state file {str(path)!r}: column 'K' holds {bad}, but the header has {n_agents} "
            "agent column triplets"
        )
    R = data[:, col["R"]]
    if np.any(R <= 0):
        raise ValueError(f"state file {str(path)!r}: column 'R' must be > 0")
    agents = data[:, [col[c] for c in _agent_columns(n_agents)]].reshape(-1, n_agents, 3)
    states = InitialStates(
        R=R.copy(),
        agent_pos=agents[..., :2].copy(),  # (n, K, 2)
        agent_phi=np.mod(agents[..., 2], 2 * np.pi),  # (n, K)
        jammer_pos=data[:, [col["jammer_x"], col["jammer_y"]]].copy(),  # (n, 2)
        jammer_vel=data[:, [col["jammer_dx"], col["jammer_dy"]]].copy(),  # (n, 2)
    )
    params: dict[str, float] = {}
    if kind == FORMAT_REFERENCE:
        params = _reference_params(path, data, col, R)
    return StateFile(states=states, idx=idx, n_agents=n_agents, format=kind, params=params)


def check_state_file(state_file: StateFile, config: RelayConfig, where: str = "state file") -> None:
    """``ValueError`` naming the field and the state's idx unless every state of the file is
    one SPEC.md allows in ``config``'s game
    (:func:`relay_gym.core.initial_states.check_initial_states`)."""
    rows = [f"idx {i}" for i in state_file.idx.tolist()]
    check_initial_states(config, state_file.states, where, rows)


def _detect_format(path: Path, header: list[str]) -> str:
    if header[:3] == ["idx", "K", "R"]:
        return FORMAT_RELAY_GYM
    if header[:3] == ["idx", "R", "Rcom"]:
        return FORMAT_REFERENCE
    raise ValueError(
        f"state file {str(path)!r}: unknown header starting {header[:4]}; expected the relay-gym "
        f"format ({','.join(relay_gym_header(1))}, one x,y,phi triplet per agent) or the "
        f"reference format ({','.join(reference_header(1))}, one triplet per agent)"
    )


def _agents_in_header(path: Path, header: list[str], kind: str) -> int:
    fixed = 3 + len(_JAMMER_COLUMNS) if kind == FORMAT_RELAY_GYM else 16
    n_agents, rest = divmod(len(header) - fixed, 3)
    make = relay_gym_header if kind == FORMAT_RELAY_GYM else reference_header
    if n_agents < 1 or rest != 0 or header != make(n_agents):
        expected = make(max(n_agents, 1))
        diff = []
        for j, (got, want) in enumerate(zip(header, expected, strict=False)):
            if got != want:
                diff.append(f"column {j + 1}: {got!r} (expected {want!r})")
        diff = diff[:3]
        raise ValueError(
            f"state file {str(path)!r}: header does not match the {kind} format "
            f"({len(header)} columns; {'; '.join(diff) or 'wrong number of columns'}); "
            f"expected {','.join(expected)}"
        )
    return n_agents


def _read_numbers(path: Path, n_columns: int) -> np.ndarray:
    rows: list[list[float]] = []
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        next(reader)
        for line_no, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != n_columns:
                raise ValueError(
                    f"state file {str(path)!r}, line {line_no}: {len(row)} fields; the header "
                    f"has {n_columns}"
                )
            try:
                rows.append([float(v) for v in row])
            except ValueError:
                raise ValueError(
                    f"state file {str(path)!r}, line {line_no}: a field is not a number"
                ) from None
    if not rows:
        raise ValueError(f"state file {str(path)!r}: no states after the header")
    data = np.array(rows, dtype=np.float64)  # (n, columns)
    if not np.isfinite(data).all():
        line = 2 + int(np.flatnonzero(~np.isfinite(data).all(axis=1))[0])
        raise ValueError(f"state file {str(path)!r}, line {line}: non-finite value")
    return data


def _integer_column(path: Path, values: np.ndarray, name: str) -> np.ndarray:
    if np.any(values != np.round(values)):
        raise ValueError(f"state file {str(path)!r}: column {name!r} must hold integers")
    return values.astype(np.int64)


def _reference_params(path: Path, data: np.ndarray, col: dict[str, int], R: np.ndarray) -> dict:
    bases = data[:, [col[c] for c in ("p_tx_x", "p_tx_y", "p_rx_y")]]
    if np.any(bases != 0.0) or np.any(data[:, col["p_rx_x"]] != R):
        raise ValueError(
            f"state file {str(path)!r}: the sender must be at (0, 0) and the receiver at (R, 0)"
        )
    params = {}
    for column, name in (("Rcom", "r_com"), ("sigma", "sigma_j"), ("beta", "gamma")):
        values = np.unique(data[:, col[column]])
        if values.shape[0] != 1:
            raise ValueError(
                f"state file {str(path)!r}: column {column!r} must be the same on every line, "
                f"got {values[:5].tolist()}"
            )
        params[name] = float(values[0])
    return params
