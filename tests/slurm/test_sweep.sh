#!/usr/bin/env bash
# CTest slurm_sweep: a small sweep submitted to a throwaway one-node cluster (cluster.sh) through
# `armsim sweep --slurm --submit --wait` (an array of shards, then the dependent merge job), whose
# merged results and report must equal those of the same sweep run unsharded, byte for byte.
# Usage: test_sweep.sh ARMSIM SPEC. Exit 77 (skipped) when Slurm is not installed.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
armsim=$1 spec=$2

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "slurm_sweep: FAILED: $*" >&2
  for f in "$tmp"/cluster/slurm/*.log; do [[ -e $f ]] && { echo "----- $f" >&2; cat "$f" >&2; }; done
  [[ -s $tmp/log/slurmctld.log ]] && { echo "----- slurmctld.log (last 40 lines)" >&2; tail -n 40 "$tmp/log/slurmctld.log" >&2; }
  exit 1
}

"$armsim" sweep "$spec" --out "$tmp/alone" --jobs 2 --quiet --no-figures >/dev/null || fail "the unsharded sweep exited $?"
rc=0
"$here/cluster.sh" run "$tmp" -- \
  "$armsim" sweep "$spec" --out "$tmp/cluster" --slurm --shards 3 --submit --wait --no-figures || rc=$?
if (( rc == 77 )); then exit 77; fi
(( rc == 0 )) || fail "armsim sweep --slurm --submit --wait exited $rc"
for f in results.csv report/report.json report/report.md report/report.csv; do
  [[ -f $tmp/cluster/$f ]] || fail "the merge job wrote no $f"
  cmp "$tmp/alone/$f" "$tmp/cluster/$f" || fail "$f differs between the unsharded and the Slurm sweep"
done
for i in 0 1 2; do [[ -f $tmp/cluster/slurm/shard-$i.log ]] || fail "array task $i left no log"; done
echo "slurm_sweep: 3 array tasks and the merge job gave the unsharded sweep's results, byte for byte"
