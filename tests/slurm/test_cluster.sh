#!/usr/bin/env bash
# CTest slurm_cluster: a 4-task array job on a throwaway one-node cluster (cluster.sh); each task
# writes its index to its own file, and all four must be there with the right contents.
# Exit 77 (skipped) when Slurm is not installed, as cluster.sh reports it.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/out"
# The job's own path is baked in: the task must not depend on what sbatch exports.
cat >"$tmp/task.sh" <<TASK
#!/bin/bash
echo "\$SLURM_ARRAY_TASK_ID" >$(printf %q "$tmp/out")/task_\$SLURM_ARRAY_TASK_ID
TASK

rc=0
"$here/cluster.sh" run "$tmp" -- \
  sbatch --wait --array=0-3 --output="$tmp/out/slurm-%A_%a.log" "$tmp/task.sh" || rc=$?
if (( rc == 77 )); then exit 77; fi

fail() {
  echo "slurm_cluster: FAILED: $*" >&2
  for f in "$tmp"/out/slurm-*.log; do
    [[ -e $f ]] && { echo "----- $f" >&2; cat "$f" >&2; }
  done
  [[ -s $tmp/log/slurmctld.log ]] && { echo "----- slurmctld.log (last 40 lines)" >&2; tail -n 40 "$tmp/log/slurmctld.log" >&2; }
  exit 1
}

(( rc == 0 )) || fail "cluster.sh run ... sbatch --wait exited $rc"
for i in 0 1 2 3; do
  f=$tmp/out/task_$i
  [[ -f $f ]] || fail "task $i wrote no $f"
  [[ $(<"$f") == "$i" ]] || fail "task $i wrote '$(<"$f")' to $f, not '$i'"
done
n=$(find "$tmp/out" -name 'task_*' | wc -l)
(( n == 4 )) || fail "$n task files, not 4"
echo "slurm_cluster: 4 array tasks ran and wrote their indices"
