#!/usr/bin/env bash
# Makes pgo/neumann.profdata, the profile that release builds are optimised with (profile-guided
# optimisation, read by rustc through tools/pgo/rustc-wrapper). Builds an instrumented neumann
# (its own target dir, without the committed profile), renders the training set with it, and
# merges the counts (llvm-profdata from Debian's llvm-19, installed with apt-get when missing:
# rustc's LLVM 22 writes raw profiles that LLVM 19 reads, and LLVM 22 reads LLVM 19's indexed
# ones). About 4 minutes on 2 cores. Rerun after changing hot code: a function whose control
# flow changed since the profile compiles as without one.
#
# The training set is every scene in scenes/ and scenes/stress/ with each sampler, at a few
# samples per pixel (the counts only need the branches' proportions), plus an animation, farm
# pieces and their merge: the profile follows what the renderer does on any scene, not a benchmark.
#
#     bash tools/pgo/train.sh        # writes pgo/neumann.profdata
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
profdata="${LLVM_PROFDATA:-/usr/lib/llvm-19/bin/llvm-profdata}"
if [ ! -x "$profdata" ]; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo -n"
    echo "pgo: installing llvm-19 (llvm-profdata)" >&2
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q llvm-19 >/dev/null \
        || { echo "pgo: apt-get install llvm-19 failed; set LLVM_PROFDATA" >&2; exit 1; }
fi
work="$root/target/pgo-train"
rm -rf "$work/raw" "$work/out"
mkdir -p "$work/raw" "$work/out"
# RUSTC_WRAPPER="" : the instrumented build must not read the old profile.
RUSTC_WRAPPER="" CARGO_TARGET_DIR="$work/target" \
    RUSTFLAGS="-C target-cpu=native -C profile-generate=$work/raw" \
    cargo build --release --bin neumann
# The build's own instrumented code (build scripts, and proc macros run inside rustc) wrote
# counts too, whenever it ran, that is for whichever crates had to be recompiled: dropped, so
# that the profile is the training renders' alone whether the build was fresh or cached.
rm -rf "$work/raw"
mkdir -p "$work/raw"
bin="$work/target/release/neumann"
for scene in scenes/*.json scenes/stress/*.json; do
    name="$(basename "$scene" .json)"
    for sampler in independent zsobol paddedsobol; do
        "$bin" render "$scene" --sampler "$sampler" --spp 4 -q -o "$work/out/$name-$sampler.exr"
    done
done
"$bin" render scenes/seed_orbit.json --frames 0..3 --spp 2 -q -o "$work/out/orbit_%d.exr"
"$bin" animate "$work/out/orbit_%d.exr" --frames 0..3 -o "$work/out/orbit.png"
"$bin" render scenes/cornell_box.json --samples 1/2 --spp 4 -q -o "$work/out/a.piece"
"$bin" render scenes/cornell_box.json --samples 2/2 --spp 4 -q -o "$work/out/b.piece"
"$bin" merge "$work/out/a.piece" "$work/out/b.piece" -q -o "$work/out/ab.exr"
mkdir -p pgo
"$profdata" merge --sparse -o pgo/neumann.profdata "$work"/raw/*.profraw
echo "pgo: wrote pgo/neumann.profdata ($(du -h pgo/neumann.profdata | cut -f1)); rebuild to use it" >&2
