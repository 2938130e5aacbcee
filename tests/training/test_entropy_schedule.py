"""The per-batch entropy decay of MAPPO (relay_gym.training.entropy_schedule)."""

from __future__ import annotations

import pytest
import torch

from relay_gym.training.entropy_schedule import EntropyDecay, decay_entropy


class _Loss(torch.nn.Module):
    def __init__(self, coeff: float) -> None:
        super().__init__()
        self.register_buffer("entropy_coeff", torch.tensor(coeff))


def test_paper_schedule_reaches_about_1e_4_after_9m_frames():
    # 0.2 * 0.995 ** 1500 (9,000,000 frames / 6,000 per batch) = 0.2 * e^(1500 ln 0.995)
    # = 0.2 * e^(-7.5188) = 0.2 * 5.43e-4 = 1.086e-4
    assert EntropyDecay(0.995).coefficient_after(0.2, 1500) == pytest.approx(1.086e-4, rel=1e-3)
    assert EntropyDecay(0.5, floor=0.03).coefficient_after(0.2, 3) == 0.03  # 0.025 < floor


def test_decay_steps_the_loss_buffer_and_survives_its_state_dict():
    loss = _Loss(0.2)
    schedule = EntropyDecay(0.5, floor=0.04)
    assert decay_entropy({"agents": loss, "other": torch.nn.Linear(1, 1)}, schedule) == {
        "agents": pytest.approx(0.1)
    }
    decay_entropy({"agents": loss}, schedule)  # 0.05
    decay_entropy({"agents": loss}, schedule)  # 0.025 -> floor 0.04
    assert float(loss.entropy_coeff) == pytest.approx(0.04)
    restored = _Loss(0.2)
    restored.load_state_dict(loss.state_dict())  # what a checkpoint carries
    assert float(restored.entropy_coeff) == pytest.approx(0.04)


@pytest.mark.parametrize("options", [{"entropy_decay": 0.0}, {"entropy_decay": 1.5},
                                     {"entropy_decay": 0.9, "entropy_floor": -1}])  # fmt: skip
def test_bad_schedules_are_refused(options):
    with pytest.raises(ValueError, match="entropy_"):
        EntropyDecay.from_algorithm(options)


def test_no_schedule_without_entropy_decay():
    assert EntropyDecay.from_algorithm({"entropy_coef": 0.2}) is None
    assert EntropyDecay.from_algorithm({"entropy_decay": 0.995}) == EntropyDecay(0.995, 0.0)
