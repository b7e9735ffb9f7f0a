#!/usr/bin/env bash
# CI test of the Slurm scripts on a one-node cluster of this machine (local_cluster.sh):
#
#   1. cornell_box, one frame as 4 sample-range tasks + the merge, submitted by submit.sh: the
#      merged EXR must equal a single-process render of the same spp and seed to float rounding
#      (neumann compare --max-pixel-rel-diff 1e-5);
#   2. seed_orbit, frames 12..14 × 2 sample ranges + a merge task per frame: the same, per frame;
#   3. a render task that fails: the array must end FAILED and its merge be cancelled (not left
#      pending for ever).
#
#   tools/slurm/ci_test.sh [--neumann PATH] [--timeout SECONDS] [--keep]
#
# --neumann: the binary (default target/release/neumann, else target/debug/neumann, which
# `cargo test` builds optimised; built with `cargo build --release` if neither exists).
# --timeout: for the jobs of each case (default 600 s). --keep: leave the temporary directory
# (cluster logs, task logs, images) in place.
#
# Skips (exit 0, `ci: slurm test skipped: <why>` on stderr) only where Slurm cannot be had: not
# root, apt-get cannot install it, or its daemons do not start. Once the cluster is up, anything
# that goes wrong is a failure (exit 1). The daemons it started are stopped on every exit.
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/../.."

bin="" timeout=600 keep=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        --neumann) [[ $# -ge 2 ]] || { echo "ci_test: --neumann needs a path" >&2; exit 2; }; bin="$2"; shift 2 ;;
        --timeout)
            [[ $# -ge 2 && "$2" =~ ^[1-9][0-9]*$ ]] || { echo "ci_test: --timeout needs seconds" >&2; exit 2; }
            timeout="$2"
            shift 2
            ;;
        --keep) keep=1; shift ;;
        *) echo "ci_test: unknown argument $1 (usage: ci_test.sh [--neumann PATH] [--timeout SECONDS] [--keep])" >&2; exit 2 ;;
    esac
done

skip() { echo "ci: slurm test skipped: $*" >&2; exit 0; }
fail() { echo "ci: slurm test FAILED: $*" >&2; exit 1; }
say() { echo "ci_test: $*" >&2; }

[[ "$(id -u)" == 0 ]] || skip "not root (the local cluster installs Slurm and runs slurmd as root)"

if [[ -z "$bin" ]]; then
    for b in target/release/neumann target/debug/neumann; do
        [[ -x "$b" ]] && { bin="$b"; break; }
    done
    if [[ -z "$bin" ]]; then
        say "no neumann binary: cargo build --release"
        cargo build --release >&2
        bin=target/release/neumann
    fi
fi
[[ -x "$bin" ]] || fail "neumann binary not executable: $bin"
bin="$(readlink -f "$bin")"

t_start=$SECONDS
# Short: munge's socket path lives in it.
dir="$(mktemp -d /tmp/nslurm.XXXXXX)"
cluster_up=0
cleanup() {
    local rc=$?
    if ((cluster_up)); then
        if ((rc != 0)); then
            # What the daemons and tasks said, for the CI log.
            for f in "$dir"/log/slurmctld.log "$dir"/log/slurmd.log "$dir"/*/logs/*.log; do
                [[ -s "$f" ]] && { echo "--- tail of $f" >&2; tail -n 20 "$f" >&2; }
            done
        fi
        tools/slurm/local_cluster.sh stop "$dir" || true
    fi
    if ((keep)); then say "kept $dir"; else rm -rf "$dir"; fi
    exit "$rc"
}
trap cleanup EXIT

set +e
env_line="$(tools/slurm/local_cluster.sh start "$dir")"
rc=$?
set -e
# The daemons may be half up on failure: stop what exists (start already did, this is cheap).
cluster_up=1
case "$rc" in
    0) ;;
    3) skip "Slurm cannot be installed here (see the line above)" ;;
    1) skip "the Slurm daemons did not start here (see the lines above)" ;;
    *) fail "local_cluster.sh start exited $rc" ;;
esac
eval "$env_line"
[[ -n "${SLURM_CONF:-}" ]] || fail "local_cluster.sh start printed no SLURM_CONF"
say "cluster up in $((SECONDS - t_start)) s; neumann: $bin"

# job_states JOB: the state of every record of JOB (array tasks, or one line for pending ones).
job_states() {
    scontrol show job "$1" --oneliner 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2
}
# wait_jobs JOB...: until every record of every JOB is in a final state; fails on timeout.
wait_jobs() {
    local deadline=$((SECONDS + timeout)) states s finished
    while :; do
        finished=1
        states=""
        for j in "$@"; do
            s="$(job_states "$j")"
            [[ -n "$s" ]] || fail "scontrol knows no job $j"
            states+=" $s"
        done
        for s in $states; do
            case "$s" in
                COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | PREEMPTED | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE) ;;
                *) finished=0 ;;
            esac
        done
        ((finished)) && return 0
        ((SECONDS < deadline)) || fail "jobs $* not finished after $timeout s (states:$states)"
        sleep 0.5
    done
}
# all_in STATE JOB: every record of JOB is in STATE.
all_in() {
    local s
    for s in $(job_states "$2"); do [[ "$s" == "$1" ]] || return 1; done
}
# submit ARGS...: submit.sh, setting render_job and merge_job from its output.
submit() {
    local outp
    outp="$(tools/slurm/submit.sh "$@" --neumann "$bin" --cpus 1 --time 10 --merge-time 10)" ||
        fail "submit.sh $* exited $?"
    render_job="$(sed -n 's/^render_job=//p' <<<"$outp")"
    merge_job="$(sed -n 's/^merge_job=//p' <<<"$outp")"
    [[ -n "$render_job" && -n "$merge_job" ]] || fail "submit.sh printed no job ids: $outp"
}

# completed LABEL: waits for the submitted render array and merge; both must complete.
completed() {
    wait_jobs "$render_job" "$merge_job"
    all_in COMPLETED "$render_job" || fail "$1: render tasks: $(job_states "$render_job" | tr '\n' ' ')"
    all_in COMPLETED "$merge_job" || fail "$1: merge tasks: $(job_states "$merge_job" | tr '\n' ' ')"
}

# 1. One frame of a static scene as 4 sample ranges.
t0=$SECONDS
out1="$dir/cornell"
submit scenes/cornell_box.json --samples 4 --spp 16 --seed 7 --out "$out1"
completed cornell_box
n_pieces=$(find "$out1/pieces" -name 'cornell_box_s*of4.piece' | wc -l)
((n_pieces == 4)) || fail "cornell_box: $n_pieces pieces, not 4"
grep -q 'rays/s' "$out1"/logs/render_*_0.log ||
    fail "cornell_box: no progress or rate line in the task log"
say "cornell_box: 4 ranges + merge in $((SECONDS - t0)) s of wall time"
"$bin" render scenes/cornell_box.json --spp 16 --seed 7 --threads 2 --quiet -o "$dir/cornell_single.exr"
"$bin" compare "$out1/cornell_box.exr" "$dir/cornell_single.exr" --max-pixel-rel-diff 1e-5 >&2 ||
    fail "cornell_box: the merged EXR differs from the single render"

# 2. Frames of an animated scene, each as 2 sample ranges, a merge task per frame.
t0=$SECONDS
out2="$dir/orbit"
submit scenes/seed_orbit.json --frames 12..14 --samples 2 --spp 8 --out "$out2"
completed seed_orbit
say "seed_orbit: 2 frames × 2 ranges + 2 merges in $((SECONDS - t0)) s of wall time"
"$bin" render scenes/seed_orbit.json --frames 12..14 --spp 8 --threads 2 --quiet -o "$dir/orbit_single_%04d.exr"
for f in 0012 0013; do
    "$bin" compare "$out2/seed_orbit_$f.exr" "$dir/orbit_single_$f.exr" --max-pixel-rel-diff 1e-5 >&2 ||
        fail "seed_orbit frame $f: the merged EXR differs from the single render"
done

# 3. A task that fails (an unknown flag): the array fails and the merge is cancelled.
t0=$SECONDS
submit scenes/cornell_box.json --samples 2 --spp 4 --out "$dir/failing" --render-args "--no-such-flag"
wait_jobs "$render_job" "$merge_job"
all_in FAILED "$render_job" || fail "failing task: render states $(job_states "$render_job" | tr '\n' ' '), not FAILED"
all_in CANCELLED "$merge_job" || fail "failing task: merge state $(job_states "$merge_job" | tr '\n' ' '), not CANCELLED"
[[ ! -e "$dir/failing/cornell_box.exr" ]] || fail "failing task: a merged EXR was written"
say "failing task: array FAILED, merge CANCELLED in $((SECONDS - t0)) s"

say "passed in $((SECONDS - t_start)) s"
