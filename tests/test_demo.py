"""``python -m relay_gym.demo``: one baseline episode per scenario, drawn and reported."""

from __future__ import annotations

from relay_gym import demo


def test_demo_writes_the_picture_and_every_scenario_delivers(tmp_path, capsys) -> None:
    assert demo.main(["--agents", "2", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "episodes.png").stat().st_size > 10_000
    lines = [line for line in capsys.readouterr().out.splitlines() if "policy=baseline" in line]
    # SPEC.md: the baseline delivers in every state, in all four scenarios
    assert [line.split()[0] for line in lines] == ["iso", "iso-jam", "dir", "dir-jam"]
    assert all("success=True" in line for line in lines)
