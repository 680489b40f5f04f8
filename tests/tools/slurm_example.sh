#!/usr/bin/env bash
# CTest slurm_example: docs/examples/slurm_library.sh run as a 3-task job array would run it
# (the task ids set by hand), then merged; the result is the library one `library add` over
# every input makes (the same sources, hashes and labels in the same order, by export).
#   slurm_example.sh TURNSTYLE EXAMPLE_SCRIPT WORK_DIR
set -euo pipefail
cli=$1 example=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
"$cli" synth chess -o "$work/set" --sets 2 --seed 7 >/dev/null
for task in 0 1 2; do
  TURNSTYLE=$cli SLURM_ARRAY_TASK_ID=$task SLURM_ARRAY_TASK_COUNT=3 "$example" add "$work/set/manifest.csv" "$work/shards" --descriptors outline
done
TURNSTYLE=$cli "$example" merge "$work/shards" "$work/merged.db"
"$cli" library add "$work/whole.db" "$work/set/manifest.csv" --descriptors outline --quiet
"$cli" library export "$work/merged.db" "$work/merged.csv" >/dev/null
"$cli" library export "$work/whole.db" "$work/whole.csv" >/dev/null
cmp "$work/merged.csv" "$work/whole.csv"
"$cli" library info "$work/merged.db" --json | grep -q '"shapes": 10'
echo "slurm example: 3 shards merged = one add ($(($(wc -l < "$work/merged.csv") - 1)) shapes)"
rm -rf "$work"
