#!/usr/bin/env bash
# Re-makes every table and figure of the README's evaluation section (run from the repo root,
# after `make eval` or `make test` has created .venv). Writes eval/out/... and docs/figures/.
set -euo pipefail
export PATH="$PWD/.venv/bin:$PATH"
F=docs/figures
rm -rf eval/out/paper_grid eval/out/planner_grid eval/out/reference500 eval/out/harness_demo eval/out/harness_over_K
relay-eval --policy baseline --scenario all --agents 1 3 5 7 9 --n-states 10000 --out eval/out/paper_grid --markdown --no-progress
relay-eval --policy baseline --scenario iso --states ../shared/reference/states_K3_first500.csv --out eval/out/reference500 --no-progress
relay-eval --policy baseline passive random models/ppo_tiny_iso_K3.zip --scenario iso --agents 3 --n-states 1000 --fallback baseline --out eval/out/harness_demo --markdown --no-progress
relay-eval --policy random --fallback baseline --scenario iso --agents 1 3 5 --n-states 1000 --out eval/out/harness_over_K --no-progress
relay-eval plot paired --results eval/out/harness_demo/results.csv --policy models/ppo_tiny_iso_K3.zip --out $F/paired_ppo_tiny_K3
relay-eval plot paired --results eval/out/harness_over_K/results.csv --policy random+fallback --out $F/paired_random_fallback_over_K
relay-eval plot trajectories --policy baseline models/ppo_tiny_iso_K3.zip --agents 3 --states 0 1 --out $F/trajectories_iso_K3
relay-eval plot histograms --policy baseline --agents 2 10 20 --n-states 1000 --out $F/value_histograms
relay-eval plot budget --agents 1 3 5 10 20 --out $F/budget
relay-eval plot gif --policy baseline --scenario dir-jam --agents 3 --state 0 --out $F/episode_dir-jam_K3.gif
relay-eval --policy planner --scenario all --agents 1 3 5 7 9 --n-states 10000 --no-baseline --out eval/out/planner_grid --markdown --no-progress
relay-eval --policy baseline planner --scenario all --agents 1 3 5 7 9 --n-states 10000 --out eval/out/planner_grid --markdown --no-progress
relay-eval plot paired --results eval/out/planner_grid/results.csv --policy planner --agents 1 3 9 --out $F/paired_planner_grid
relay-eval plot trajectories --policy baseline planner --scenario dir-jam --agents 3 --states 0 1 2 --out $F/trajectories_planner_dir-jam_K3
python -m relay_gym.baseline.budget_plot --out $F/budget_vs_R.png
python -m relay_gym.demo --out demo && cp demo/episodes.png $F/demo_episodes.png
