#!/usr/bin/env bash
# opo eval beyond one process: GNU parallel runs a 4-job batch as 4 shard processes and
# `opo eval merge` combines them (docs/evaluation.md shows the same for Slurm); a batch killed
# with SIGKILL mid-run and rerun finishes the remaining runs only; runs that fail are recorded
# with their reason without stopping the batch, and --retry-failed runs them again.
# Usage: eval_processes.sh OPO_BINARY SOURCE_DIR
set -euo pipefail
opo=$1
src=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

robot="$src/robot/config/wam_diffdrive.yaml"
meshes="$src/datasets/meshes"
cat > "$T/stand.yaml" <<YAML
name: stand
room: {min: [-3.5, -3.5], max: [3.5, 3.5], wall_height_m: 2.5}
objects:
  - {id: stand, label: nightstand, mesh: $meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [0, 0, 0], yaw_rad: 0.4}
robot: {config: $robot, start: [-2.6, -0.8, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}
YAML
cat > "$T/chair.yaml" <<YAML
name: chair
room: {min: [-3.0, -4.0], max: [4.0, 3.0], wall_height_m: 2.5}
objects:
  - {id: chair, label: chair, mesh: $meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: [0.5, 0, 0], yaw_rad: -0.9}
robot: {config: $robot, start: [-2.0, 1.0, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}
YAML
scenes="$T/stand.yaml,$T/chair.yaml"

# 1. Four shards as four independent processes, two at a time; then merged.
parallel --halt now,fail=1 -j 2 "$opo" --log-level warn eval --scenes "$scenes" --fidelity quick \
  --shard {}/4 --jobs 1 --out "$T/shard{}" ::: 1 2 3 4 > "$T/parallel.out" 2> "$T/parallel.err" || { cat "$T/parallel.err" >&2; fail "parallel"; }
"$opo" --log-level warn eval merge "$T/shard1" "$T/shard2" "$T/shard3" "$T/shard4" --out "$T/merged" > "$T/merge.out" 2>&1 \
  || { cat "$T/merge.out" >&2; fail "merge"; }
for key in '"jobs": 4' '"finished": 4' '"failed": 0' '"scenes": 2'; do
  grep -q "$key" "$T/merged/summary.json" || fail "merged summary.json lacks $key"
done
[ "$(ls "$T/merged/runs" | wc -l)" -eq 4 ] || fail "merged runs/ does not hold 4 runs"

# 2. SIGKILL after the first run finished, then rerun: only the rest runs, no partial folder stays.
"$opo" --log-level warn eval --scenes "$scenes" --fidelity quick --jobs 1 --out "$T/killed" 2> "$T/killed.err" &
pid=$!
for _ in $(seq 1200); do
  [ "$(ls "$T/killed/runs" 2>/dev/null | wc -l)" -ge 1 ] && break
  sleep 0.1
done
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
done_before=$(ls "$T/killed/runs" | wc -l)  # renamed into place: finished (ls skips .partial-*)
[ "$done_before" -ge 1 ] && [ "$done_before" -lt 4 ] || fail "expected 1-3 finished runs at the kill, got $done_before"
first=$(ls "$T/killed/runs" | head -1)
stamp=$(stat -c %y "$T/killed/runs/$first/run.json")
"$opo" --log-level warn eval --scenes "$scenes" --fidelity quick --jobs 2 --out "$T/killed" 2> "$T/rerun.err" > /dev/null \
  || { cat "$T/rerun.err" >&2; fail "rerun"; }
grep -q "4 runs, $done_before already finished, $((4 - done_before)) to run" "$T/rerun.err" || { cat "$T/rerun.err" >&2; fail "rerun did not resume"; }
[ "$(stat -c %y "$T/killed/runs/$first/run.json")" = "$stamp" ] || fail "a finished run was run again"
[ -z "$(ls -A "$T/killed/runs" | grep '^\.partial-' || true)" ] || fail "a partial run folder stayed"
grep -q '"finished": 4' "$T/killed/summary.json" || fail "resumed summary is not complete"

# 3. The chair's scene file disappears after the batch started (it was checked then): its runs
#    fail, the batch goes on and exits 1; with the file back, --retry-failed finishes them.
cp "$T/chair.yaml" "$T/chair.yaml.kept"
"$opo" --log-level warn eval --scenes "$scenes" --fidelity quick --jobs 1 --out "$T/failing" 2> "$T/failing.err" > /dev/null &
pid=$!
for _ in $(seq 100); do [ -d "$T/failing/runs" ] && break; sleep 0.1; done
rm "$T/chair.yaml"
rc=0
wait "$pid" || rc=$?
[ "$rc" -eq 1 ] || { cat "$T/failing.err" >&2; fail "a batch with failed runs exited $rc, expected 1"; }
grep -q '"failed": 2' "$T/failing/summary.json" || fail "the failures are not in summary.json"
grep -q "chair_seed1_opo | .*chair.yaml" "$T/failing/summary.md" || fail "summary.md does not give the failure's reason"
grep -q '"status": "ok"' "$T/failing/runs/stand_seed1_orbit/run.json" || fail "the batch stopped at the failure"
mv "$T/chair.yaml.kept" "$T/chair.yaml"
"$opo" --log-level warn eval --scenes "$scenes" --fidelity quick --jobs 2 --out "$T/failing" 2> "$T/noretry.err" > /dev/null || true
grep -q "4 already finished, 0 to run" "$T/noretry.err" || fail "failed runs were rerun without --retry-failed"
"$opo" --log-level warn eval --scenes "$scenes" --fidelity quick --jobs 2 --retry-failed --out "$T/failing" 2> "$T/retry.err" > /dev/null \
  || { cat "$T/retry.err" >&2; fail "--retry-failed"; }
grep -q "2 already finished, 2 to run" "$T/retry.err" || fail "--retry-failed did not run exactly the failed runs"
grep -q '"failed": 0' "$T/failing/summary.json" || fail "the retried batch still has failures"
echo "eval_processes: ok (4 shards through GNU parallel merged; killed after $done_before runs, resumed; failures recorded, retried)"
