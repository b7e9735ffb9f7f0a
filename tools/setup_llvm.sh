#!/usr/bin/env bash
# Makes Mitsuba's llvm_ad_spectral variant usable: installs Debian's libllvm19 when libLLVM 19
# is missing (needs root and the Debian package registry) and prints the library's path, to be
# exported as DRJIT_LIBLLVM_PATH:
#     export DRJIT_LIBLLVM_PATH="$(tools/setup_llvm.sh)"
# References are rendered with llvm_ad_spectral (validation/README.md, "Mitsuba's scalar RNG").
# Exits non-zero, with a message on stderr, when the library cannot be installed.
set -euo pipefail
lib="${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1}"
if [ ! -e "$lib" ]; then
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "setup_llvm: $lib is missing and there is no apt-get; install LLVM 19 and set DRJIT_LIBLLVM_PATH" >&2
        exit 1
    fi
    sudo=""
    if [ "$(id -u)" != 0 ]; then
        if command -v sudo >/dev/null 2>&1; then sudo="sudo -n"; else
            echo "setup_llvm: installing libllvm19 needs root" >&2; exit 1; fi
    fi
    echo "setup_llvm: installing libllvm19" >&2
    export DEBIAN_FRONTEND=noninteractive
    if ! timeout 240 $sudo apt-get install -y -q libllvm19 >/dev/null 2>&1; then
        timeout 120 $sudo apt-get update -q >/dev/null 2>&1 || true
        timeout 240 $sudo apt-get install -y -q libllvm19 >/dev/null 2>&1 \
            || { echo "setup_llvm: apt-get install libllvm19 failed" >&2; exit 1; }
    fi
    [ -e "$lib" ] || { echo "setup_llvm: libllvm19 installed but $lib is missing" >&2; exit 1; }
fi
echo "$lib"
