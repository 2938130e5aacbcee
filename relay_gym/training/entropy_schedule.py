"""An entropy coefficient that decays geometrically per collected batch (the paper's MAPPO).

The paper's MAPPO starts with entropy coefficient 0.2 and multiplies it by 0.995 after every
batch (about 1e-4 after 1,500 batches of 6,000 frames = 9M frames). TorchRL's PPO losses keep
the coefficient as the buffer ``entropy_coeff`` of the loss module, so it is part of the loss's
state dict: BenchMARL's checkpoints carry the decayed value and a resumed run continues the
schedule where it stopped.

:func:`decay_entropy` applies one step of the schedule to every group's loss of a BenchMARL
experiment; the MAPPO / IPPO trainer calls it once per collected batch when the run's
``hyperparams.algorithm`` carries ``entropy_decay`` (factor per batch, in (0, 1]) and optionally
``entropy_floor`` (the coefficient never goes below it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class EntropyDecay:
    """``coefficient <- max(coefficient * factor, floor)`` after every collected batch."""

    factor: float
    floor: float = 0.0

    def __post_init__(self) -> None:
        f, lo = self.factor, self.floor
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0.0 < f <= 1.0:
            raise ValueError(f"entropy_decay: got {f!r}; allowed: a number in (0, 1]")
        if isinstance(lo, bool) or not isinstance(lo, (int, float)) or lo < 0:
            raise ValueError(f"entropy_floor: got {lo!r}; allowed: a number >= 0")

    @staticmethod
    def from_algorithm(options: Mapping[str, Any]) -> EntropyDecay | None:
        """The schedule named in a run's ``hyperparams.algorithm`` mapping (None: constant)."""
        if options.get("entropy_decay") is None:
            return None
        return EntropyDecay(options["entropy_decay"], options.get("entropy_floor", 0.0))

    def coefficient_after(self, start: float, batches: int) -> float:
        """The coefficient after ``batches`` collected batches, starting from ``start``."""
        return max(start * self.factor**batches, self.floor)


def decay_entropy(losses: Mapping[str, Any], schedule: EntropyDecay) -> dict[str, float]:
    """One step of ``schedule`` on every loss module of ``losses`` (BenchMARL's
    ``experiment.losses``, group -> loss) that has an ``entropy_coeff`` buffer; returns the new
    coefficient per group."""
    import torch

    out = {}
    for group, loss in losses.items():
        coeff = getattr(loss, "entropy_coeff", None)
        if not isinstance(coeff, torch.Tensor):
            continue
        with torch.no_grad():
            coeff.mul_(schedule.factor).clamp_(min=schedule.floor)
        out[group] = float(coeff)
    return out
