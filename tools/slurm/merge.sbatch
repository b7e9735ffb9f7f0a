#!/usr/bin/env bash
#SBATCH --job-name=neumann-merge
#SBATCH --requeue
#SBATCH --open-mode=append
# Merges the sample-range pieces render.sbatch wrote into one EXR per frame. submit.sh submits it
# as an array of one task per frame (task 0 for a static scene), after the render array
# (--dependency=afterok). The variables are render.sbatch's (NEUMANN_OUT, NEUMANN_NAME,
# NEUMANN_BIN, NEUMANN_FRAMES, NEUMANN_RANGES, NEUMANN_SCENE for the default name), and:
#
#   NEUMANN_MERGE_STATE  1: also write the merged film state, OUT/NAME[_FFFF].piece, so that
#                        more samples can be rendered and merged into it later (default 0)
#
# Task t merges OUT/pieces/NAME_FFFF_s*ofN.piece for frame A + t into OUT/NAME_FFFF.exr (static:
# OUT/pieces/NAME_s*ofN.piece into OUT/NAME.exr). All N pieces must be there; neumann merge
# refuses pieces of another scene, frame, resolution or version and overlapping sample ranges,
# and merges identical duplicates once. Exit 0 only if the EXR was written.
set -euo pipefail

fail() { echo "merge.sbatch: $*" >&2; exit 2; }

bin="${NEUMANN_BIN:-neumann}"
command -v "$bin" >/dev/null 2>&1 || fail "neumann binary not found on $(hostname): $bin"
out="${NEUMANN_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/neumann-out}"
if [[ -n "${NEUMANN_NAME:-}" ]]; then
    name="$NEUMANN_NAME"
elif [[ -n "${NEUMANN_SCENE:-}" ]]; then
    name="$(basename "$NEUMANN_SCENE" .json)"
else
    fail "set NEUMANN_NAME (or NEUMANN_SCENE) to name the pieces"
fi
ranges="${NEUMANN_RANGES:-}"
[[ "$ranges" =~ ^[1-9][0-9]*$ ]] || fail "NEUMANN_RANGES must be the number of sample ranges: ${ranges:-unset}"
t="${SLURM_ARRAY_TASK_ID:-0}"
[[ "$t" =~ ^[0-9]+$ ]] || fail "bad SLURM_ARRAY_TASK_ID: $t"

stem="$name"
frames="${NEUMANN_FRAMES:-}"
if [[ -n "$frames" ]]; then
    [[ "$frames" =~ ^([0-9]+)\.\.([0-9]+)$ ]] || fail "NEUMANN_FRAMES must be A..B: $frames"
    frame=$((BASH_REMATCH[1] + t))
    ((frame < BASH_REMATCH[2])) || fail "task $t is past the last frame of $frames"
    stem="$(printf '%s_%04d' "$name" "$frame")"
elif ((t > 0)); then
    fail "task $t of a static scene (only task 0 exists)"
fi

pieces=()
missing=()
for ((k = 1; k <= ranges; k++)); do
    p="$out/pieces/${stem}_s${k}of${ranges}.piece"
    if [[ -f "$p" ]]; then pieces+=("$p"); else missing+=("$p"); fi
done
((${#missing[@]} == 0)) || fail "${#missing[@]} of $ranges pieces missing, e.g. ${missing[0]}"

args=(merge "${pieces[@]}" -o "$out/$stem.exr")
[[ "${NEUMANN_MERGE_STATE:-0}" == 1 ]] && args+=(--state "$out/$stem.piece")
echo "merge.sbatch: job ${SLURM_JOB_ID:-?} on $(hostname): $ranges pieces -> $out/$stem.exr" >&2
exec "$bin" "${args[@]}"
