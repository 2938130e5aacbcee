#!/bin/bash
# relay-sweep on a Ray cluster inside one Slurm allocation (docs/cluster.md). Not tested on a
# Slurm machine (none here); the Ray commands are those tried over 127.0.0.1 in the guide.
#
#   sbatch train/grids/ray_sweep.sbatch train/grids/reduced_iso.yaml
#
# Needs: the repository (and its .venv) on a filesystem every node mounts at the same path, the
# grid's `out` on it too, and ~/.ray/auth_token shared (home on the shared filesystem) or copied.
#SBATCH --job-name=relay-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=relay-sweep-%j.log
set -euo pipefail
GRID=${1:?usage: sbatch ray_sweep.sbatch GRID.yaml}
REPO=${REPO:-$SLURM_SUBMIT_DIR}
cd "$REPO"
source .venv/bin/activate
export RAY_AUTH_MODE=token
ray get-auth-token --generate >/dev/null   # creates ~/.ray/auth_token once (shared home)

nodes=($(scontrol show hostnames "$SLURM_JOB_NODELIST"))
head=${nodes[0]}
head_ip=$(srun --nodes=1 --ntasks=1 -w "$head" hostname --ip-address | awk '{print $1}')
port=6379
# Ray's temp folder on node-local disk (short path: Ray's socket names must stay short)
tmp=/tmp/ray_$SLURM_JOB_ID

srun --nodes=1 --ntasks=1 -w "$head" \
  ray start --head --node-ip-address="$head_ip" --port=$port --temp-dir="$tmp" \
  --num-cpus="$SLURM_CPUS_PER_TASK" --include-dashboard=false --disable-usage-stats --block &
sleep 30
for node in "${nodes[@]:1}"; do
  srun --nodes=1 --ntasks=1 -w "$node" \
    ray start --address="$head_ip:$port" --num-cpus="$SLURM_CPUS_PER_TASK" \
    --disable-usage-stats --block &
done
sleep 30
ray status --address="$head_ip:$port"

# The sweep is resumable: if the allocation ends, submit the same job again.
relay-sweep "$GRID" --backend ray --address "$head_ip:$port" --cpus-per-run 2 --no-progress
status=$?
relay-sweep report "$(python -c "import sys, yaml; print(yaml.safe_load(open(sys.argv[1]))['out'])" "$GRID")" || true
# Ending the job step stops the `ray start --block` processes on every node (Slurm signals them).
exit $status
