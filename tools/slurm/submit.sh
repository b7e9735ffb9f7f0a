#!/usr/bin/env bash
# Submits a neumann render to Slurm in one command: a job array (render.sbatch) and, when the
# samples are split, the merge (merge.sbatch) with --dependency=afterok on the whole array.
#
#   tools/slurm/submit.sh SCENE [options]
#
#   --frames A..B       frames A to B-1 of an animated scene, one task per frame (× --samples)
#   --frame F           one frame: --frames F..F+1
#   --samples N         split each frame's samples into N disjoint ranges, one task each, and
#                       merge them (one merge task per frame); default 1: tasks write EXRs
#   --spp S             samples per pixel (default: the scene's)
#   --seed S            random seed (default: the scene's)
#   --out DIR           shared output directory (default: ./neumann-out)
#   --name NAME         output name stem (default: the scene file's name)
#   --neumann PATH      neumann binary every node can run (default: neumann on PATH, else this
#                       checkout's target/release/neumann)
#   --partition P       partition (default: the cluster's default)
#   --cpus C            CPUs (= render threads) per task (default 1)
#   --mem MB            memory per render task in MB (default: estimated, see below)
#   --merge-mem MB      memory of a merge task in MB (default: estimated)
#   --time T            time limit per render task, sbatch format (default: the partition's)
#   --merge-time T      time limit per merge task (default: the partition's)
#   --max-parallel M    run at most M render tasks at once (array throttle %M)
#   --merge-state       merge also writes the film state OUT/NAME[_FFFF].piece, to add to later
#   --render-args ARGS  extra render flags, e.g. "--spectral-bands 8" (split on spaces)
#   --sbatch-arg ARG    passed to both sbatch calls (repeatable), e.g. --sbatch-arg=--account=x
#   --dry-run           print the sbatch commands instead of running them
#
# Prints `render_job=ID` and, with --samples N > 1, `merge_job=ID` on stdout (a summary on
# stderr). Outputs: OUT/NAME_FFFF.exr (NAME.exr for a static scene); pieces in OUT/pieces/;
# task logs in OUT/logs/. Bad arguments: one line on stderr, exit 2.
#
# Memory estimate (MB, rounded up to 64; neumann refuses a film larger than the memory it may
# use, so an estimate that is too small fails fast rather than being killed later):
#   render = 1.25 × (64 MiB + P × (2·8·(11+B) + 4·C + 3) + 16 × mesh bytes)
#   merge  = 1.25 × (64 MiB + P × (2·8·(11+B) + 4·C + 3))
# P pixels; B spectral bands; C float channels written (3, +3 with --variance, +B with bands).
# The film holds 11+B f64 per pixel (weight and its square, RGB sums, 6 second moments, bands), the EXR C
# f32 planes, the PNG 3 bytes. A render holds about two films' worth (measured 1.9–2.1× at
# 1920×1080), a merge the sum and the one piece it is reading, whatever the number of pieces.
# 64 MiB covers the process itself (31 MiB measured at 64×64), 16 × mesh bytes the meshes and
# their BVH (measured 272 B/triangle of RSS, 19 B/triangle of binary PLY: 14×), 1.25 the rest.
# Measured against it in docs/farm.md.
set -euo pipefail

here="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")" && pwd)"
usage_line="usage: submit.sh SCENE [--frames A..B | --frame F] [--samples N] [--spp S] [--seed S] [--out DIR] [--name NAME] [--neumann PATH] [--partition P] [--cpus C] [--mem MB] [--merge-mem MB] [--time T] [--merge-time T] [--max-parallel M] [--merge-state] [--render-args ARGS] [--sbatch-arg ARG] [--dry-run]"
bad() { echo "submit.sh: $*" >&2; exit 2; }

scene="" frames="" ranges=1 spp="" seed="" out="$PWD/neumann-out" name="" bin="" partition=""
cpus=1 mem="" merge_mem="" time_limit="" merge_time="" max_parallel="" merge_state=0
render_args="" dry_run=0
extra_sbatch=()

# need_value FLAG VALUE...: the flag has a value.
need_value() { [[ $# -ge 2 && -n "$2" ]] || bad "$1 needs a value"; }
is_uint() { [[ "$1" =~ ^[0-9]+$ ]]; }

while [[ $# -gt 0 ]]; do
    flag="$1"
    value=""
    # --flag=value is accepted as well as --flag value.
    if [[ "$flag" == --*=* ]]; then
        value="${flag#*=}"
        flag="${flag%%=*}"
        set -- "$flag" "$value" "${@:2}"
    fi
    case "$flag" in
        -h | --help)
            sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
            exit 0
            ;;
        --frames)
            need_value "$@"
            [[ "$2" =~ ^([0-9]+)\.\.([0-9]+)$ ]] || bad "--frames must be A..B (frames A to B-1): $2"
            ((BASH_REMATCH[2] > BASH_REMATCH[1])) || bad "--frames $2 is empty (B must be > A)"
            frames="$((10#${BASH_REMATCH[1]}))..$((10#${BASH_REMATCH[2]}))"
            shift 2
            ;;
        --frame)
            need_value "$@"
            is_uint "$2" || bad "--frame must be a frame number: $2"
            frames="$((10#$2))..$((10#$2 + 1))"
            shift 2
            ;;
        --samples)
            need_value "$@"
            [[ "$2" =~ ^[1-9][0-9]*$ ]] || bad "--samples must be a number of ranges ≥ 1: $2"
            ranges="$2"
            shift 2
            ;;
        --spp)
            need_value "$@"
            [[ "$2" =~ ^[1-9][0-9]*$ ]] || bad "--spp must be a positive integer: $2"
            spp="$2"
            shift 2
            ;;
        --seed)
            need_value "$@"
            is_uint "$2" || bad "--seed must be a non-negative integer: $2"
            seed="$2"
            shift 2
            ;;
        --out) need_value "$@"; out="$2"; shift 2 ;;
        --name)
            need_value "$@"
            [[ "$2" =~ ^[A-Za-z0-9._-]+$ ]] || bad "--name may hold letters, digits, '.', '_', '-' only: $2"
            name="$2"
            shift 2
            ;;
        --neumann) need_value "$@"; bin="$2"; shift 2 ;;
        --partition) need_value "$@"; partition="$2"; shift 2 ;;
        --cpus)
            need_value "$@"
            [[ "$2" =~ ^[1-9][0-9]*$ ]] || bad "--cpus must be a positive integer: $2"
            cpus="$2"
            shift 2
            ;;
        --mem | --merge-mem)
            need_value "$@"
            [[ "$2" =~ ^[1-9][0-9]*$ ]] || bad "$1 must be megabytes, a positive integer: $2"
            if [[ "$1" == --mem ]]; then mem="$2"; else merge_mem="$2"; fi
            shift 2
            ;;
        --time | --merge-time)
            need_value "$@"
            # sbatch's forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S.
            [[ "$2" =~ ^([0-9]+-)?[0-9]+(:[0-9]+){0,2}$ ]] || bad "$1 must be a Slurm time (M, H:M:S, D-H:M:S): $2"
            if [[ "$1" == --time ]]; then time_limit="$2"; else merge_time="$2"; fi
            shift 2
            ;;
        --max-parallel)
            need_value "$@"
            [[ "$2" =~ ^[1-9][0-9]*$ ]] || bad "--max-parallel must be a positive integer: $2"
            max_parallel="$2"
            shift 2
            ;;
        --merge-state) merge_state=1; shift ;;
        --render-args) need_value "$@"; render_args="$2"; shift 2 ;;
        --sbatch-arg) need_value "$@"; extra_sbatch+=("$2"); shift 2 ;;
        --dry-run) dry_run=1; shift ;;
        -*) bad "unknown option $1 (see --help)" ;;
        *)
            [[ -z "$scene" ]] || bad "one scene only (got $scene and $1)"
            scene="$1"
            shift
            ;;
    esac
done

[[ -n "$scene" ]] || bad "no scene given ($usage_line)"
[[ -f "$scene" ]] || bad "scene not found: $scene"
scene="$(readlink -f "$scene")"
[[ -n "$name" ]] || name="$(basename "$scene" .json)"
mkdir -p "$out" 2>/dev/null || bad "cannot create the output directory $out"
out="$(readlink -f "$out")"

# The binary: as given (made absolute if it is a path), neumann on PATH, or this checkout's.
if [[ -z "$bin" ]]; then
    if command -v neumann >/dev/null 2>&1; then
        bin="$(command -v neumann)"
    else
        bin="$here/../../target/release/neumann"
    fi
fi
if [[ "$bin" == */* ]]; then
    [[ -x "$bin" ]] || bad "neumann binary not found or not executable: $bin (give --neumann PATH)"
    bin="$(readlink -f "$bin")"
else
    command -v "$bin" >/dev/null 2>&1 || bad "neumann binary not on PATH: $bin (give --neumann PATH)"
fi
command -v sbatch >/dev/null 2>&1 || ((dry_run)) || bad "sbatch not found: no Slurm client on this machine"

# What the render needs to know of the scene, from its canonical form (checked as a render
# checks it, so a bad scene fails here, not in a thousand tasks): film size, frames, spp, meshes.
canonical="$("$bin" scene --canonical "$scene" 2>&1)" || bad "$(head -n 1 <<<"$canonical")"
info=""
if command -v jq >/dev/null 2>&1; then
    info="$(jq -r '[.sensor.film.width, .sensor.film.height, (.animation.frames // 0),
        .sensor.sampler.sample_count,
        ([.. | objects | .filename? | strings] | unique | join("\t"))] | join(" ")' <<<"$canonical")"
elif command -v python3 >/dev/null 2>&1; then
    info="$(python3 -c '
import json, sys
s = json.load(sys.stdin)
files = set()
def walk(v):
    if isinstance(v, dict):
        if isinstance(v.get("filename"), str): files.add(v["filename"])
        for x in v.values(): walk(x)
    elif isinstance(v, list):
        for x in v: walk(x)
walk(s)
f = s["sensor"]["film"]
print(f["width"], f["height"], (s.get("animation") or {}).get("frames", 0),
      s["sensor"]["sampler"]["sample_count"], "\t".join(sorted(files)))' <<<"$canonical")"
fi

width="" height="" scene_frames="" scene_spp="" mesh_bytes=0
if [[ -n "$info" ]]; then
    read -r width height scene_frames scene_spp meshes <<<"$info"
    if [[ -n "${meshes:-}" ]]; then
        IFS=$'\t' read -r -a mesh_list <<<"$meshes"
        for m in "${mesh_list[@]}"; do
            mesh_bytes=$((mesh_bytes + $(stat -c %s "$m")))
        done
    fi
    if ((scene_frames > 0)); then
        [[ -n "$frames" ]] || bad "$scene is animated ($scene_frames frames): give --frames A..B or --frame F"
        ((${frames#*..} <= scene_frames)) || bad "--frames $frames goes past the scene's $scene_frames frames"
    else
        [[ -z "$frames" ]] || bad "$scene is not animated: --frames/--frame does not apply"
    fi
    s="${spp:-$scene_spp}"
    ((ranges <= s)) || bad "--samples $ranges is more ranges than the $s samples per pixel"
elif [[ -z "$mem" ]] || { ((ranges > 1)) && [[ -z "$merge_mem" ]]; }; then
    bad "neither jq nor python3 here to read the scene: give --mem (and --merge-mem)"
fi

# Memory per task (MB), as documented at the top.
read -r -a render_words <<<"$render_args"
bands=0 variance=0
for ((i = 0; i < ${#render_words[@]}; i++)); do
    w="${render_words[i]}"
    case "$w" in
        --spectral-bands) bands="${render_words[i + 1]:-0}" ;;
        --spectral-bands=*) bands="${w#*=}" ;;
        --variance) variance=1 ;;
    esac
done
is_uint "$bands" || bad "--render-args: --spectral-bands needs a number: $bands"
mib=$((1 << 20))
round_mb() { echo $(((($1 * 5 / 4 + mib - 1) / mib + 63) / 64 * 64)); }
if [[ -n "$width" ]]; then
    pixels=$((width * height))
    planes=$((3 + 3 * variance + bands))
    est_render="$(round_mb $((64 * mib + pixels * (2 * 8 * (11 + bands) + 4 * planes + 3) + 16 * mesh_bytes)))"
    est_merge="$(round_mb $((64 * mib + pixels * (2 * 8 * (11 + bands) + 4 * planes + 3))))"
    [[ -n "$mem" ]] || mem="$est_render"
    [[ -n "$merge_mem" ]] || merge_mem="$est_merge"
fi

nframes=1
if [[ -n "$frames" ]]; then
    nframes=$((${frames#*..} - ${frames%..*}))
fi
ntasks=$((nframes * ranges))
mkdir -p "$out/logs"
# Outputs of an earlier submission under the same names: tasks of a sequence (--frames) skip the
# complete ones and fail on ones of other settings rather than overwrite them; a static scene's
# are rendered again. Said here, before a thousand tasks say it.
earlier="$({ find "$out" "$out/pieces" -maxdepth 1 \( -name "${name}_*.exr" -o -name "${name}.exr" \
    -o -name "${name}_*.piece" \) 2>/dev/null || true; } | wc -l)"
if ((earlier > 0)); then
    echo "submit.sh: note: $out already holds $earlier output(s) named $name…: tasks of a sequence skip the complete ones and fail on ones of other settings (spp, seed); a static scene's are rendered again" >&2
fi

# The jobs read their parameters from the environment (sbatch exports it: --export=ALL), which
# keeps values with commas or spaces intact, as --export=VAR=value would not.
export NEUMANN_SCENE="$scene" NEUMANN_OUT="$out" NEUMANN_NAME="$name" NEUMANN_BIN="$bin"
export NEUMANN_FRAMES="$frames" NEUMANN_RANGES="$ranges" NEUMANN_SPP="$spp" NEUMANN_SEED="$seed"
export NEUMANN_RENDER_ARGS="$render_args" NEUMANN_MERGE_STATE="$merge_state"

common=(--parsable --export=ALL --chdir="$out")
[[ -n "$partition" ]] && common+=(--partition="$partition")
common+=("${extra_sbatch[@]}")

array="0-$((ntasks - 1))"
[[ -n "$max_parallel" ]] && array+="%$max_parallel"
render_cmd=(sbatch "${common[@]}" --array="$array" --cpus-per-task="$cpus" --mem="$mem"
    --output="$out/logs/render_%A_%a.log")
[[ -n "$time_limit" ]] && render_cmd+=(--time="$time_limit")
render_cmd+=("$here/render.sbatch")

# The merge is an array of one task per frame; if a render task fails it is cancelled
# (--kill-on-invalid-dep), not left pending for ever.
merge_cmd=(sbatch "${common[@]}" --array="0-$((nframes - 1))" --cpus-per-task=1 --mem="$merge_mem"
    --kill-on-invalid-dep=yes --output="$out/logs/merge_%A_%a.log")
[[ -n "$merge_time" ]] && merge_cmd+=(--time="$merge_time")

spp_text="${spp:-${scene_spp:-default}}"
what="${frames:+frames $frames, }$ranges sample range(s) per frame of $spp_text spp"
if ((dry_run)); then
    printf 'NEUMANN_%s\n' "SCENE=$scene" "OUT=$out" "NAME=$name" "BIN=$bin" "FRAMES=$frames" \
        "RANGES=$ranges" "SPP=$spp" "SEED=$seed" "RENDER_ARGS=$render_args" "MERGE_STATE=$merge_state"
    echo "${render_cmd[*]}"
    ((ranges > 1)) && echo "${merge_cmd[*]} --dependency=afterok:RENDER_JOB $here/merge.sbatch"
    exit 0
fi

render_job="$("${render_cmd[@]}")" || { echo "submit.sh: sbatch of the render array failed" >&2; exit 1; }
render_job="${render_job%%;*}"
echo "render_job=$render_job"
echo "submit.sh: render array $render_job: $ntasks task(s) ($what), $cpus CPU(s) and ${mem} MB each" >&2
if ((ranges > 1)); then
    merge_job="$("${merge_cmd[@]}" --dependency="afterok:$render_job" "$here/merge.sbatch")" || {
        echo "submit.sh: sbatch of the merge failed; cancel the render array with: scancel $render_job" >&2
        exit 1
    }
    merge_job="${merge_job%%;*}"
    echo "merge_job=$merge_job"
    echo "submit.sh: merge $merge_job: $nframes task(s) after $render_job succeeds, ${merge_mem} MB each" >&2
fi
echo "submit.sh: outputs in $out (logs in $out/logs)" >&2
