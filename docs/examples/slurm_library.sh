#!/usr/bin/env bash
# A large `library add` as a Slurm job array, then one merge (docs/library.md, "Sharded runs").
#
#   jid=$(sbatch --parsable --array=0-15 docs/examples/slurm_library.sh add MANIFEST SHARD_DIR [ADD OPTIONS...])
#   sbatch --dependency=afterok:$jid docs/examples/slurm_library.sh merge SHARD_DIR LIBRARY.db
#
# Each array task computes the features of its block of the inputs (`--shard I/N`, I the task
# id, N the tasks) into SHARD_DIR/shard_I.db, on the cores Slurm gave it; a task that is
# requeued or run again skips what its shard holds. The merge adds the shards in task order,
# so LIBRARY.db is the library one `library add` over every input makes. Outside Slurm the
# same script runs with SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT set by hand (CTest
# slurm_example does).
#SBATCH --job-name=turnstyle-library
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
set -euo pipefail
turnstyle=${TURNSTYLE:-turnstyle}
mode=${1:?usage: slurm_library.sh add MANIFEST SHARD_DIR [options] | merge SHARD_DIR LIBRARY.db}
case "$mode" in
  add)
    manifest=${2:?MANIFEST} dir=${3:?SHARD_DIR}
    shift 3
    task=${SLURM_ARRAY_TASK_ID:?not an array task} count=${SLURM_ARRAY_TASK_COUNT:?not an array task}
    mkdir -p "$dir"
    exec "$turnstyle" library add "$dir/shard_$task.db" "$manifest" --shard "$task/$count" \
      --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet "$@"
    ;;
  merge)
    dir=${2:?SHARD_DIR} library=${3:?LIBRARY.db}
    # In task order (shard_10 after shard_9), and every task's shard present.
    n=$(find "$dir" -maxdepth 1 -name 'shard_*.db' | wc -l)
    [ "$n" -gt 0 ] || { echo "slurm_library.sh: no shard in $dir" >&2; exit 1; }
    shards=()
    for ((i = 0; i < n; ++i)); do
      [ -f "$dir/shard_$i.db" ] || { echo "slurm_library.sh: $dir/shard_$i.db is missing ($n shards)" >&2; exit 1; }
      shards+=("$dir/shard_$i.db")
    done
    exec "$turnstyle" library merge "$library" "${shards[@]}"
    ;;
  *)
    echo "slurm_library.sh: add or merge, not '$mode'" >&2
    exit 2
    ;;
esac
