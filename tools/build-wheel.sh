#!/usr/bin/env bash
# The portable wheel: one fpps wheel for any x86-64 Linux with Python, its libraries inside.
#   bash tools/build-wheel.sh [OUT_DIR]   (after tools/install-deps.sh; default dist/; needs PyPI)
# pip builds it from this tree against the system's packages (FPPS_WHEEL: XRT left out, as an
# Alveo host's XRT must match its card's driver); auditwheel (PyPI) copies what the extension
# module and the bundled fpps tool (fpps/bin/fpps) need beyond the manylinux tag's libraries (the
# OpenCL ICD loader, OpenMP's runtime, LZ4) into fpps.libs/ and points both at them by RPATH.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/dist}"
work="$(mktemp -d /tmp/fpps-wheel.XXXXXX)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
export PATH="$work/venv/bin:$PATH"  # auditwheel runs patchelf from PATH
pip install -q --upgrade pip
pip install -q "auditwheel>=6.8" patchelf wheel
pip wheel -q --no-deps -w "$work/raw" -Ccmake.define.FPPS_WHEEL=ON "$root"
auditwheel repair -w "$work/repaired" "$work"/raw/fpps-*.whl
wheel="$(ls "$work"/repaired/fpps-*manylinux*.whl)"
# Every library the module and the tool load is in the wheel or one the tag allows (no libOpenCL,
# libgomp or liblz4 of the build machine's).
wheel unpack -d "$work/unpacked" "$wheel" >/dev/null
tree="$(echo "$work"/unpacked/fpps-*)"
for elf in "$tree"/fpps/_fpps*.so "$tree/fpps/bin/fpps"; do
  for needed in $(patchelf --print-needed "$elf"); do
    case "$needed" in
      libc.so.6 | libm.so.6 | libstdc++.so.6 | libgcc_s.so.1 | ld-linux-x86-64.so.2 | libpthread.so.0 | libdl.so.2) ;;
      *) [ -e "$tree/fpps.libs/$needed" ] || { echo "build-wheel: $elf needs $needed from outside the wheel"; exit 1; } ;;
    esac
  done
done
mkdir -p "$out"
cp "$wheel" "$out/"
auditwheel show "$out/$(basename "$wheel")" | grep -A1 "consistent with"
echo "bundled in fpps.libs: $(ls "$tree/fpps.libs" | tr '\n' ' ')"
echo "wrote $out/$(basename "$wheel") ($(du -k "$wheel" | cut -f1) KiB)"
