#!/usr/bin/env bash
# Run the relay-train commands of a queue file one after the other, resumably.
#
#   train/run_queue.sh QUEUE_FILE
#
# Each non-comment line of QUEUE_FILE is one relay-train command whose --out is runs/<name>.
# A run whose status.json says "finished" is skipped; a run folder that exists is continued
# with --resume (a session that ends mid-run loses nothing but the steps since the last
# checkpoint); the output of each run goes to runs/<name>.log.
set -uo pipefail
cd "$(dirname "$0")/.."
queue=$1
RELAY_TRAIN=${RELAY_TRAIN:-.venv/bin/relay-train}
while IFS= read -r line; do
  [[ -z "$line" || "$line" == \#* ]] && continue
  out=$(sed -E 's/.*--out ([^ ]+).*/\1/' <<<"$line")
  if [[ -f "$out/status.json" ]] && grep -q '"finished"' "$out/status.json"; then
    echo "skip (finished): $out"; continue
  fi
  args=${line#relay-train }
  extra=()
  [[ -d "$out" ]] && extra=(--resume)
  mkdir -p "$(dirname "$out")"
  echo "$(date -u +%FT%TZ) start: $line ${extra[*]}"
  # shellcheck disable=SC2086
  nice -n 5 $RELAY_TRAIN $args "${extra[@]}" --no-progress >>"$out.log" 2>&1
  echo "$(date -u +%FT%TZ) exit $?: $out"
done <"$queue"
