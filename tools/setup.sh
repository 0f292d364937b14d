#!/usr/bin/env bash
# Set up a fresh Debian/Ubuntu machine for scenegen: system packages, the virtual environment at .venv/,
# and the project with every engine (bpy 5.0.1, Mitsuba 3, torch + kornia, pycolmap, OpenCV).
# Idempotent: a second run checks a stamp and returns in well under a second.
set -euo pipefail
cd "$(dirname "$0")/.."

STAMP=.venv/.setup-stamp
WANT=$(cat pyproject.toml tools/setup.sh | sha256sum | cut -d' ' -f1)
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$WANT" && -x .venv/bin/scenegen ]]; then
    echo "[setup] .venv is up to date"
    exit 0
fi

# System packages: libllvm19 for Mitsuba's LLVM variant (Debian 12's default libLLVM 15 crashes it),
# chromium for the report's headless-browser test.
DEBS=(libllvm19 chromium)
missing=()
for p in "${DEBS[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if (( ${#missing[@]} )); then
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    echo "[setup] installing Debian packages: ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# bpy 5.0.1 ships wheels for CPython 3.11 only.
PY=$(command -v python3.11 || command -v python3)
if ! "$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    echo "[setup] error: scenegen needs Python 3.11 (bpy 5.0.1 has wheels for 3.11 only); found $("$PY" --version)" >&2
    exit 2
fi
[[ -x .venv/bin/python ]] || "$PY" -m venv .venv

# Without an NVIDIA GPU take the small CPU build of torch; with one, the ordinary requirement below
# resolves to a CUDA build.
if ! command -v nvidia-smi >/dev/null 2>&1 && ! .venv/bin/python -c 'import torch' 2>/dev/null; then
    echo "[setup] no NVIDIA GPU: installing the CPU build of torch"
    .venv/bin/pip install -q torch==2.13.0
fi
# Keep the torch that is installed (the CPU build above, or one the user chose): torchvision, which
# pytorchfwd requires, would otherwise pull a newer torch (a CUDA build) along with it.
CONSTRAINTS=()
if TORCH=$(.venv/bin/python -c 'import torch; print(torch.__version__.split("+")[0])' 2>/dev/null); then
    echo "torch==$TORCH" > .venv/torch-constraint.txt
    CONSTRAINTS=(-c .venv/torch-constraint.txt)
fi
echo "[setup] installing scenegen and its engines into .venv (first time: a few minutes)"
.venv/bin/pip install -q -e '.[all]' "${CONSTRAINTS[@]}"
echo "$WANT" > "$STAMP"
echo "[setup] done: .venv/bin/scenegen is ready"
