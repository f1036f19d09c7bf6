#!/usr/bin/env bash
# Creates .venv (gitignored) with Open3D (CPU build) and numpy for the reference checks
# and speed comparisons in scripts/. Idempotent; run from anywhere.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

# open3d-cpu's wheel links against libusb-1.0 (Debian: libusb-1.0-0), libgomp and libGL.
need=()
for lib in libusb-1.0.so.0 libgomp.so.1 libGL.so.1; do
    ldconfig -p | grep -q "$lib" || need+=("$lib")
done
if [ ${#need[@]} -gt 0 ]; then
    echo "installing system libraries for open3d (missing: ${need[*]})" >&2
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update
    $SUDO apt-get install -y libusb-1.0-0 libgomp1 libgl1
fi

python3 -m venv .venv
.venv/bin/pip install --quiet --upgrade pip
.venv/bin/pip install --quiet open3d-cpu numpy
.venv/bin/python -c "import open3d, numpy; print('open3d', open3d.__version__, 'numpy', numpy.__version__)"
