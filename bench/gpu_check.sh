#!/usr/bin/env bash
# The GPU checks in one script, for a machine with an NVIDIA GPU (under 8 minutes):
#   1. a fresh venv holding a CUDA build of torch: the interpreter's own where it has one
#      (--system-site-packages), else `pip install torch` from $TORCH_INDEX_URL;
#   2. prefenvs installed into it (pip; PIP_FIND_LINKS=<folder of wheels> works offline);
#   3. tests/gpu (FastSAC, PEBBLE and MOSAIC on cuda; one update against the CPU's);
#   4. bench/gpu_speed.py: steps/s on the GPU beside the CPU.
# Usage: bash bench/gpu_check.sh [VENV_DIR]    (default: a new folder under $TMPDIR, removed)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
TORCH_INDEX_URL=${TORCH_INDEX_URL:-https://download.pytorch.org/whl/cu124}
venv=${1:-$(mktemp -d)/venv}
[ -n "${1:-}" ] || trap 'rm -rf "$(dirname "$venv")"' EXIT
start=$SECONDS

if "$PYTHON" -c 'import torch, sys; sys.exit(0 if torch.cuda.is_available() else 1)' 2>/dev/null
then
  echo "== using the interpreter's CUDA torch"
  "$PYTHON" -m venv --system-site-packages "$venv"
else
  echo "== installing a CUDA torch from $TORCH_INDEX_URL"
  "$PYTHON" -m venv "$venv"
  "$venv/bin/python" -m pip install -q torch --index-url "$TORCH_INDEX_URL"
fi
# the CUDA build stays: pip may not replace it by the project's CPU pin (fails loudly instead)
pin=$(mktemp)
"$venv/bin/python" -c 'import torch; print("torch==" + torch.__version__)' > "$pin"
isolation=()  # offline machines have no index to build in isolation from
"$venv/bin/python" -c 'import setuptools' 2>/dev/null && isolation=(--no-build-isolation)
"$venv/bin/python" -m pip install -q "${isolation[@]}" -e '.[test]' --constraint "$pin"
rm -f "$pin"
"$venv/bin/python" -c 'import torch; assert torch.cuda.is_available(), "torch sees no GPU";
print("torch", torch.__version__, torch.cuda.get_device_name())'
echo "== installed in $((SECONDS - start)) s"

timeout 300 "$venv/bin/python" -m pytest -q -p no:cacheprovider tests/gpu -rs
echo "== GPU tests done at $((SECONDS - start)) s"
timeout 150 "$venv/bin/python" bench/gpu_speed.py --steps 1000
echo "== done in $((SECONDS - start)) s"
