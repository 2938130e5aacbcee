"""rl-zoo3 end to end: a tiny PPO run with the shipped --conf-file module on a relay ID, its run
folder (VecNormalize statistics included) played by relay-eval."""

import csv
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rl_zoo3")

from relay_gym.evaluation.cli import main as eval_main  # noqa: E402
from relay_gym.models.zoo import _Normalized, is_zoo_run_folder  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_tiny_rl_zoo3_run_is_played_by_relay_eval(tmp_path):
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "relay_gym/RelayIso-v0",
           "--gym-packages", "relay_gym", "--conf-file", "relay_gym.training.zoo_hyperparams",
           "-n", "256", "-f", str(tmp_path / "logs"), "--eval-freq", "-1", "--seed", "0",
           "--num-threads", "1", "--hyperparams", "n_envs:2", "n_steps:32", "batch_size:32",
           "n_epochs:1", "--env-kwargs", "n_agents:2"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    run = tmp_path / "logs" / "ppo" / "relay_gym-RelayIso-v0_1"
    assert is_zoo_run_folder(run)
    vn_path = run / "relay_gym-RelayIso-v0" / "vecnormalize.pkl"
    assert vn_path.exists()
    # the harness normalizes observations exactly as the saved VecNormalize does
    with open(vn_path, "rb") as f:
        vn = pickle.load(f)
    obs = np.random.default_rng(0).normal(0, 3, (5, vn.obs_rms.mean.shape[0])).astype(np.float32)
    np.testing.assert_allclose(_Normalized(vn_path)(obs), vn.normalize_obs(obs), rtol=1e-5)
    out = tmp_path / "ev"
    assert eval_main(["--policy", str(run), "--agents", "2", "--scenario", "iso",
                      "--n-states", "4", "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    with open(out / "results.csv") as f:
        assert sum(r["policy"] == str(run) for r in csv.DictReader(f)) == 4
    # another K than the run's is refused with the trained K named
    with pytest.raises(SystemExit):
        eval_main(["--policy", str(run), "--agents", "3", "--scenario", "iso", "--n-states", "2",
                   "--out", str(tmp_path / "ev3"), "--no-progress"])  # fmt: skip
