#!/usr/bin/env bash
# Measures what splitting one frame into Slurm tasks buys on this machine (docs/farm.md): wall
# time from submit.sh to the final EXR on a one-node local cluster (local_cluster.sh), for
#
#   - one process, no Slurm, --threads = all cores (the baseline);
#   - 1 task × 1 CPU, 1 task × all CPUs (EXR written by the task, no merge);
#   - N tasks × 1 CPU + the merge, for each N of --tasks;
#
# and, from the task logs (render --stats), each task's scene load time (which includes the BVH
# build) and BVH build time.
# Prints a Markdown table on stdout. Repeats are interleaved (every configuration once, then
# again), and each cell is the median.
#
#   tools/slurm/speedup.sh [--scene S] [--frame F] [--spp N] [--tasks "2 4"] [--repeats R]
#                          [--neumann PATH]
#
# Defaults: scenes/seed_orbit.json, frame 12, 256 spp, tasks "2 4", 3 repeats, target/release.
# Needs root (the local cluster); takes a few minutes per repeat at the defaults.
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/../.."

scene=scenes/seed_orbit.json frame=12 spp=256 tasks="2 4" repeats=3 bin=target/release/neumann
bad() { echo "speedup.sh: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
    [[ $# -ge 2 ]] || bad "$1 needs a value"
    case "$1" in
        --scene) scene="$2" ;;
        --frame) frame="$2" ;;
        --spp) spp="$2" ;;
        --tasks) tasks="$2" ;;
        --repeats) repeats="$2" ;;
        --neumann) bin="$2" ;;
        *) bad "unknown option $1" ;;
    esac
    shift 2
done
[[ -x "$bin" ]] || bad "no neumann binary at $bin (cargo build --release, or --neumann PATH)"
bin="$(readlink -f "$bin")"
[[ -f "$scene" ]] || bad "scene not found: $scene"
cpus="$(nproc)"
frame_args=()
frame_opt=()
if [[ -n "$frame" ]]; then
    frame_args=(--frames "$frame..$((frame + 1))")
    frame_opt=(--frame "$frame")
fi
stem="$(basename "$scene" .json)"
[[ -n "$frame" ]] && stem="$(printf '%s_%04d' "$stem" "$frame")"

dir="$(mktemp -d /tmp/nspeed.XXXXXX)"
trap 'tools/slurm/local_cluster.sh stop "$dir" >/dev/null 2>&1 || true; rm -rf "$dir"' EXIT
eval "$(tools/slurm/local_cluster.sh start "$dir")"

now() { date +%s.%N; }
job_done() {
    local s
    for s in $(scontrol show job "$1" --oneliner | grep -o 'JobState=[A-Z_]*' | cut -d= -f2); do
        case "$s" in
            COMPLETED) ;;
            FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) echo "speedup.sh: job $1 $s" >&2; exit 1 ;;
            *) return 1 ;;
        esac
    done
}
# run_slurm NAME NTASKS CPUS: submit, wait for the last job, print the wall seconds.
run_slurm() {
    local out="$dir/$1" t0 ids last
    rm -rf "$out"
    t0="$(now)"
    ids="$(tools/slurm/submit.sh "$scene" "${frame_opt[@]}" --samples "$2" --cpus "$3" --spp "$spp" \
        --out "$out" --neumann "$bin" 2>/dev/null)"
    last="$(sed -n 's/^merge_job=//p' <<<"$ids")"
    [[ -n "$last" ]] || last="$(sed -n 's/^render_job=//p' <<<"$ids")"
    # The EXR appears by a rename, so its existence is the end; polling a file costs next to
    # nothing, scontrol (checked every 2 s for a failed job) would cost a share of a core.
    local i=0
    until [[ -f "$out/$stem.exr" ]]; do
        if ((++i % 40 == 0)) && job_done "$last"; then
            [[ -f "$out/$stem.exr" ]] || { echo "speedup.sh: job $last done, no $out/$stem.exr" >&2; exit 1; }
        fi
        sleep 0.05
    done
    echo "$(now) - $t0" | bc
}
run_plain() {
    local t0
    # A sequence skips a frame whose EXR is complete: each run starts without it.
    rm -f "$dir"/plain_*.exr
    t0="$(now)"
    "$bin" render "$scene" "${frame_args[@]}" --spp "$spp" --threads "$cpus" --quiet \
        -o "$dir/plain_%04d.exr" >/dev/null 2>&1
    echo "$(now) - $t0" | bc
}

load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
configs=("plain" "1x1" "1x$cpus")
for n in $tasks; do configs+=("${n}x1"); done
declare -A times
for ((r = 1; r <= repeats; r++)); do
    for c in "${configs[@]}"; do
        if [[ "$c" == plain ]]; then
            t="$(run_plain)"
        else
            t="$(run_slurm "$c" "${c%x*}" "${c#*x}")"
        fi
        times[$c]+="$t "
        echo "speedup.sh: repeat $r, $c: $t s" >&2
    done
done

median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
# Per-task phases from the last repeat's logs (neumann render --stats; merge's own output).
phases() {
    local logs=("$dir/$1"/logs/render_*.log) load bvh
    load="$(grep -ho 'scene load [0-9.]* s' "${logs[@]}" | awk '{s+=$3} END {printf "%.3f", s/NR}')"
    bvh="$(grep -ho 'BVH build [0-9.]* s' "${logs[@]}" | awk '{s+=$3} END {printf "%.3f", s/NR}')"
    echo "$load $bvh"
}

minimum() { tr ' ' '\n' <<<"$1" | grep . | sort -g | head -n 1; }
base="$(median "${times[1x1]}")"
echo "| configuration | wall s, median of $repeats (min) | speed-up over 1 task × 1 CPU | over one process, $cpus threads | scene load s/task (BVH included) | of it BVH s |"
echo "|---|---|---|---|---|---|"
plain="$(median "${times[plain]}")"
for c in "${configs[@]}"; do
    m="$(median "${times[$c]}")"
    lo="$(minimum "${times[$c]}")"
    if [[ "$c" == plain ]]; then
        label="one process, $cpus threads, no Slurm"
        ph="— —"
    else
        n="${c%x*}" k="${c#*x}"
        label="$n task(s) × $k CPU"
        ((n == 1)) || label+=" + merge"
        ph="$(phases "$c")"
    fi
    read -r load bvh <<<"$ph"
    printf '| %s | %.2f (%.2f) | %.2f | %.2f | %s | %s |\n' "$label" "$m" "$lo" "$(echo "$base / $m" | bc -l)" \
        "$(echo "$plain / $m" | bc -l)" "$load" "$bvh"
done
echo
echo "$(basename "$scene")${frame:+ frame $frame}, $spp spp, $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')); load average (1, 5, 15 min) at the start $load_start, at the end $(cut -d' ' -f1-3 /proc/loadavg)."
echo "All runs (s): $(for c in "${configs[@]}"; do printf '%s: %s; ' "$c" "${times[$c]% }"; done)"
