"""Statistics of the evaluation harness against hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from relay_gym.evaluation.paired import pair_with_baseline, summarize_paired
from relay_gym.evaluation.stats import (
    bootstrap_ci,
    bootstrap_distribution,
    describe,
    iqm,
    iqm_weights,
    paired_difference,
    r_bins,
    win_share,
)


def test_iqm_of_one_to_eight_is_mean_of_three_to_six():
    # n = 8 is divisible by 4: drop 1, 2 and 7, 8; (3 + 4 + 5 + 6) / 4 = 4.5
    assert iqm(np.array([8, 1, 7, 2, 6, 3, 5, 4])) == pytest.approx(4.5)


def test_iqm_fractional_weights():
    # n = 5: value i covers [i/5, (i+1)/5]; overlaps with [0.25, 0.75] are 0, 0.15, 0.2, 0.15, 0
    # -> IQM of 1..5 = (0.15*2 + 0.2*3 + 0.15*4) / 0.5 = 1.5 / 0.5 = 3
    assert iqm_weights(5) == pytest.approx([0.0, 0.3, 0.4, 0.3, 0.0])
    # skewed: [0, 0, 0, 10, 100]: 0.3*0 + 0.4*0 + 0.3*10 = 3
    assert iqm(np.array([100.0, 0, 0, 10, 0])) == pytest.approx(3.0)
    # n = 6: overlaps 0, 1/12, 1/6, 1/6, 1/12, 0 -> (2/12 + 3/6 + 4/6 + 5/12) / 0.5 = 3.5
    assert iqm(np.arange(1.0, 7.0)) == pytest.approx(3.5)
    # n = 1 and n = 2: the value itself, the mean of both
    assert iqm(np.array([7.0])) == pytest.approx(7.0)
    assert iqm(np.array([1.0, 3.0])) == pytest.approx(2.0)


def test_constant_sample_has_zero_width_interval():
    lo, hi = bootstrap_ci(np.full(17, 2.5), "mean", n_resamples=200)
    assert lo == hi == 2.5
    d = describe(np.full(9, -1.0), n_resamples=100)
    assert d["iqm_lo"] == d["iqm_hi"] == d["median"] == -1.0


def test_stratified_resampling_keeps_the_strata_mix():
    # Two strata, constant within each: 3 zeros and 3 ones. A stratified resample always holds
    # 3 zeros and 3 ones, so its mean is 0.5 exactly; an unstratified one varies.
    x = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    strata = np.array([0, 0, 0, 1, 1, 1])
    assert bootstrap_ci(x, "mean", strata, n_resamples=300) == (0.5, 0.5)
    lo, hi = bootstrap_ci(x, "mean", None, n_resamples=300)
    assert lo < 0.5 < hi


def test_two_point_bootstrap_interval():
    # [0, 1]: a resample mean is 0, 0.5 or 1 with probabilities 1/4, 1/2, 1/4, so the 2.5% and
    # 97.5% quantiles over many resamples are 0 and 1.
    assert bootstrap_ci([0.0, 1.0], "mean", n_resamples=4000) == (0.0, 1.0)
    dist = bootstrap_distribution([0.0, 1.0], "mean", n_resamples=4000, seed=3)
    assert set(np.unique(dist)) == {0.0, 0.5, 1.0}
    assert np.mean(dist == 0.5) == pytest.approx(0.5, abs=0.03)


def test_bootstrap_is_seeded():
    rng = np.random.default_rng(1)
    x = rng.normal(size=50)
    assert bootstrap_ci(x, "iqm", seed=7) == bootstrap_ci(x, "iqm", seed=7)
    assert bootstrap_ci(x, "iqm", seed=7) != bootstrap_ci(x, "iqm", seed=8)


def test_paired_difference_of_shifted_copy_is_the_shift():
    base = np.array([1.0, 2.0, 4.0, 8.0, 3.0])
    d = paired_difference(base + 0.5, base, strata=[0, 0, 1, 1, 1], n_resamples=200)
    assert d == {"diff": 0.5, "diff_lo": 0.5, "diff_hi": 0.5}


def test_win_share_counts_strict_wins_and_ties_apart():
    # policy > baseline in states 0 and 3, equal in state 1, worse in 2: 2/4 wins, 1/4 ties
    assert win_share([2.0, 1.0, 0.0, 5.0], [1.0, 1.0, 1.0, 4.0]) == {
        "win_share": 0.5,
        "tie_share": 0.25,
    }


def test_r_bins():
    # K = 3: R in [3, 4) -> bin 0 (dense), [4, 5) -> 1, [5, 6) -> 2, [6, 7] -> 3; label 3*4 + bin
    got = r_bins([3.0, 3.99, 4.0, 5.5, 6.5, 7.0], 3).tolist()
    assert got == [12, 12, 13, 14, 15, 15]


def test_bad_input():
    with pytest.raises(ValueError, match="statistic"):
        bootstrap_ci([1.0], "mode")
    with pytest.raises(ValueError, match="strata"):
        bootstrap_ci([1.0, 2.0], strata=[0])
    with pytest.raises(ValueError, match="n_resamples"):
        bootstrap_ci([1.0], n_resamples=0)
    with pytest.raises(ValueError, match="finite"):
        bootstrap_ci([1.0, math.nan])


def _results(rows):
    cols = list(zip(*rows, strict=True))
    return {
        "idx": np.array(cols[0]),
        "K": np.array(cols[1]),
        "scenario": np.array(cols[2]),
        "policy": np.array(cols[3]),
        "R": np.array(cols[4], dtype=float),
        "success": np.array(cols[5], dtype=bool),
        "T_del": np.array(cols[6]),
        "D_tot": np.array(cols[7], dtype=float),
        "V": np.array(cols[8], dtype=float),
        "budget": np.ones(len(rows)),
    }


def test_paired_columns_and_summary():
    # idx, K, scenario, policy, R, success, T_del, D_tot, V
    res = _results(
        [
            (0, 1, "iso", "baseline", 1.5, 1, 10, 2.0, 1.0),
            (1, 1, "iso", "baseline", 3.5, 1, 20, 4.0, 0.5),
            (0, 1, "iso", "p", 1.5, 1, 8, 3.0, 1.25),
            (1, 1, "iso", "p", 3.5, 0, 58, 0.0, -0.25),
            (2, 1, "iso", "p", 2.0, 1, 5, 1.0, 0.75),  # no baseline row for idx 2
            (0, 1, "dir", "baseline", 1.5, 1, 99, 9.0, 9.0),  # another scenario: not paired
        ]
    )
    p = pair_with_baseline(res)
    assert p["V_base"][2:5].tolist()[:2] == [1.0, 0.5]
    assert math.isnan(p["V_base"][4])
    assert p["dV"][2:4].tolist() == [0.25, -0.75]
    assert p["dT_del"][2:4].tolist() == [-2.0, 38.0]
    assert p["dD_tot"][2:4].tolist() == [1.0, -4.0]
    assert p["dV"][0] == 0.0
    (row,) = summarize_paired(res, [("iso", 1, "p", np.arange(3))], n_resamples=50)
    # success 2/3; V mean (1.25 - 0.25 + 0.75) / 3; T_del over successes (8 + 5) / 2
    assert row["n"] == 3 and row["n_paired"] == 2
    assert row["success_rate"] == pytest.approx(2 / 3)
    assert row["V_mean"] == pytest.approx(1.75 / 3)
    assert row["T_del_mean"] == pytest.approx(6.5)
    # paired over idx 0, 1: dV = (0.25 - 0.75) / 2 = -0.25; T_del over both-delivered idx 0: -2
    assert row["dV_mean"] == pytest.approx(-0.25)
    assert row["dT_del_mean"] == pytest.approx(-2.0)
    assert row["dD_tot_mean"] == pytest.approx(-1.5)
    assert row["win_share"] == 0.5 and row["tie_share"] == 0.0
    # T_del strata: each state of idx 0, 2 is its own R-bin (1.5 -> bin 0, 2.0 -> bin 1), so the
    # stratified interval of the mean T_del is degenerate
    assert row["T_del_mean_lo"] == row["T_del_mean_hi"] == 6.5


def test_write_paired_csv(tmp_path) -> None:
    from relay_gym.evaluation.paired import write_paired_csv

    res = _results(
        [(0, 1, "iso", "baseline", 1.5, 1, 10, 2.0, 1.0), (0, 1, "iso", "p", 1.5, 0, 58, 3.0, -0.5)]
    )
    path = tmp_path / "paired.csv"
    write_paired_csv(path, pair_with_baseline(res))
    head, base, pol = path.read_text().splitlines()
    assert head.endswith("success_base,V_base,T_del_base,D_tot_base,dV,dT_del,dD_tot")
    # p on state 0: dV = -0.5 - 1.0 = -1.5, dT_del = 58 - 10 = 48, dD_tot = 3.0 - 2.0 = 1.0
    assert pol == "0,1,iso,p,1.5,0,58,3.0,-0.5,1.0,1.0,1.0,10.0,2.0,-1.5,48.0,1.0"
