#!/usr/bin/env bash
#SBATCH --job-name=neumann-render
#SBATCH --requeue
#SBATCH --open-mode=append
# One task of a neumann render array: one frame of a sequence (to EXR), or one sample range of
# one frame (to a piece that merge.sbatch combines). tools/slurm/submit.sh submits it; it can also
# be submitted by hand with the variables below exported (sbatch passes the environment).
#
#   NEUMANN_SCENE   scene file (required; a path every node can read)
#   NEUMANN_OUT     output directory (default: $SLURM_SUBMIT_DIR/neumann-out)
#   NEUMANN_NAME    output name stem (default: the scene file's name without .json)
#   NEUMANN_BIN     the neumann binary (default: neumann on PATH)
#   NEUMANN_FRAMES  A..B: frames A to B-1 of an animated scene (default: none, a static scene)
#   NEUMANN_RANGES  N: split each frame's samples into N ranges, one task each (default 1)
#   NEUMANN_SPP     samples per pixel (default: the scene's)
#   NEUMANN_SEED    random seed (default: the scene's)
#   NEUMANN_RENDER_ARGS  extra render flags, split on spaces (e.g. "--spectral-bands 8")
#
# Task t = SLURM_ARRAY_TASK_ID (array 0..F*N-1 for F frames) renders frame A + t/N, sample
# range t%N + 1 of N. With N = 1 it writes OUT/NAME_FFFF.exr (NAME.exr for a static scene); with
# N > 1 OUT/pieces/NAME_FFFF_sKofN.piece (NAME_sKofN.piece), the names neumann gives pieces by
# default. Threads: SLURM_CPUS_PER_TASK.
#
# A requeued or re-run task is safe: neumann writes every output to a temporary file and renames
# it, and a stopped render (Slurm's SIGTERM at a time limit or preemption) writes no frame and no
# piece under its final name; a rerun renders the same samples bit for bit. A frame's EXR or
# piece that is already complete is skipped (with --frames; a static scene's piece is rewritten,
# identical), and a file of other settings under the name fails the task instead of being
# overwritten.
set -euo pipefail

fail() { echo "render.sbatch: $*" >&2; exit 2; }

scene="${NEUMANN_SCENE:-}"
[[ -n "$scene" ]] || fail "NEUMANN_SCENE is not set (the scene file to render)"
[[ -f "$scene" ]] || fail "scene not found on $(hostname): $scene"
bin="${NEUMANN_BIN:-neumann}"
command -v "$bin" >/dev/null 2>&1 || fail "neumann binary not found on $(hostname): $bin"
out="${NEUMANN_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/neumann-out}"
name="${NEUMANN_NAME:-$(basename "$scene" .json)}"
ranges="${NEUMANN_RANGES:-1}"
[[ "$ranges" =~ ^[1-9][0-9]*$ ]] || fail "NEUMANN_RANGES must be a positive integer: $ranges"
t="${SLURM_ARRAY_TASK_ID:-}"
[[ "$t" =~ ^[0-9]+$ ]] || fail "SLURM_ARRAY_TASK_ID is not set: submit as an array (sbatch --array=0-…)"

frames="${NEUMANN_FRAMES:-}"
frame=""
if [[ -n "$frames" ]]; then
    [[ "$frames" =~ ^([0-9]+)\.\.([0-9]+)$ ]] || fail "NEUMANN_FRAMES must be A..B: $frames"
    first="${BASH_REMATCH[1]}" end="${BASH_REMATCH[2]}"
    ((end > first)) || fail "NEUMANN_FRAMES $frames is empty"
    frame=$((first + t / ranges))
    ((frame < end)) || fail "task $t is past the last frame of $frames ($ranges ranges per frame)"
elif ((t >= ranges)); then
    fail "task $t is past the last of $ranges sample ranges"
fi
k=$((t % ranges + 1))

# Without a terminal neumann prints plain progress lines (%, Mrays/s, ETA) to the task's log;
# --stats adds the scene load and BVH build times (the serial part of docs/farm.md's model).
args=(render "$scene" --stats)
# One thread per allocated CPU (all of the node's cores would oversubscribe a shared node).
args+=(--threads "${SLURM_CPUS_PER_TASK:-1}")
[[ -n "${NEUMANN_SPP:-}" ]] && args+=(--spp "$NEUMANN_SPP")
[[ -n "${NEUMANN_SEED:-}" ]] && args+=(--seed "$NEUMANN_SEED")
[[ -n "$frame" ]] && args+=(--frames "$frame..$((frame + 1))")
if ((ranges > 1)); then
    mkdir -p "$out/pieces"
    args+=(--samples "$k/$ranges")
    if [[ -n "$frame" ]]; then
        args+=(-o "$out/pieces/${name}_%04d_s${k}of${ranges}.piece")
    else
        args+=(-o "$out/pieces/${name}_s${k}of${ranges}.piece")
    fi
else
    mkdir -p "$out"
    if [[ -n "$frame" ]]; then
        args+=(-o "$out/${name}_%04d.exr")
    else
        args+=(-o "$out/${name}.exr")
    fi
fi
if [[ -n "${NEUMANN_RENDER_ARGS:-}" ]]; then
    read -r -a extra <<<"$NEUMANN_RENDER_ARGS"
    args+=("${extra[@]}")
fi

echo "render.sbatch: job ${SLURM_ARRAY_JOB_ID:-?}_$t on $(hostname): ${frame:+frame $frame, }samples $k/$ranges, threads ${SLURM_CPUS_PER_TASK:-1}" >&2
echo "render.sbatch: $bin ${args[*]}" >&2
exec "$bin" "${args[@]}"
