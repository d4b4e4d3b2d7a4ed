#!/usr/bin/env bash
# The portable wheel on a machine with nothing but Python: a bare Debian 12 made by
# `debootstrap --variant=minbase` (from the mirror this machine's apt uses) with only python3-venv
# and ca-certificates added (the host's CA bundle copied in, for pip), no -dev package, no FLANN,
# OpenCL or PCL. The wheel is pip-installed into a venv there (NumPy and rosbags from PyPI), then:
# fpps odometry on a ROS 2 MCAP recording, fpps align, the README's Python example, fpps devices
# (no OpenCL device, said plainly) and the version; first, that those libraries really are absent.
# Then Debian's PoCL is added, and the wheel's opencl backend runs on it.
#   bash tools/test-wheel.sh [WHEEL]   (as root; default: the newest dist/fpps-*manylinux*.whl)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
wheel="${1:-$(ls -t "$root"/dist/fpps-*manylinux*.whl | head -n 1)}"
bare="$(mktemp -d /tmp/fpps-bare.XXXXXX)"
cleanup() {
  umount "$bare/proc" "$bare/sys" 2>/dev/null || true
  rm -rf "$bare"
}
trap cleanup EXIT
# The network as this machine reaches it (a proxy, a PyPI mirror), nothing else of its environment.
passed=()
for v in http_proxy https_proxy no_proxy HTTP_PROXY HTTPS_PROXY NO_PROXY PIP_INDEX_URL PIP_EXTRA_INDEX_URL PIP_TRUSTED_HOST; do
  if [ -n "${!v:-}" ]; then passed+=("$v=${!v}"); fi
done
in_bare() { chroot "$bare" /usr/bin/env -i PATH=/opt/fpps/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
  DEBIAN_FRONTEND=noninteractive PIP_CERT=/etc/ssl/certs/host-ca.crt PIP_DISABLE_PIP_VERSION_CHECK=1 \
  ${passed[@]+"${passed[@]}"} "$@"; }
mirror="$(sed -n 's/^URIs: *\([^ ]*\).*/\1/p' /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -n 1)"
[ -n "$mirror" ] || mirror="$(sed -n 's/^deb \(\[[^]]*\] \)\?\([^ ]*\) bookworm .*/\2/p' /etc/apt/sources.list 2>/dev/null | head -n 1)"
mirror="${mirror:-http://deb.debian.org/debian}"
command -v debootstrap >/dev/null || apt-get install -y -q debootstrap >/dev/null
echo "test-wheel: a bare Debian 12 from $mirror"
debootstrap --variant=minbase bookworm "$bare" "$mirror" >"$bare.log" 2>&1 || { tail -n 20 "$bare.log"; exit 1; }
rm -f "$bare.log"
cp /etc/resolv.conf "$bare/etc/resolv.conf"
for conf in /etc/apt/apt.conf.d/*; do  # apt's network settings (a proxy, a snapshot's expired dates)
  if grep -q '^Acquire::' "$conf" 2>/dev/null; then cp "$conf" "$bare/etc/apt/apt.conf.d/"; fi
done
mount -t proc proc "$bare/proc"  # as any machine or container has them
mount -t sysfs sys "$bare/sys"
in_bare apt-get install -y -q --no-install-recommends python3-venv ca-certificates >/dev/null
cp /etc/ssl/certs/ca-certificates.crt "$bare/etc/ssl/certs/host-ca.crt"
[ -f /etc/pip.conf ] && sed '/find-links/d' /etc/pip.conf >"$bare/etc/pip.conf"

# Nothing of what fpps was built against is there.
in_bare sh -c '! dpkg-query -W -f "\${Package}\n" | grep -E -- "-dev$|flann|opencl|pcl|libgomp|xrt"' ||
  { echo "test-wheel: the bare Debian has a package it must not"; exit 1; }
for absent in /usr/include/eigen3 /etc/OpenCL /usr/lib/x86_64-linux-gnu/libOpenCL.so.1 \
              /usr/lib/x86_64-linux-gnu/libgomp.so.1 /usr/lib/x86_64-linux-gnu/libflann_cpp.so.1.9; do
  [ ! -e "$bare$absent" ] || { echo "test-wheel: $absent is there"; exit 1; }
done

mkdir -p "$bare/work"
cp "$wheel" "$bare/work/"
cp "$root/python/tests/recordings.py" "$bare/work/"
sed -n '/^## Python/,/^```$/p' "$root/README.md" | sed '1,/^```python/d;/^```$/d' >"$bare/work/readme_example.py"
in_bare python3 -m venv /opt/fpps
in_bare pip install -q "/work/$(basename "$wheel")"
version="$(sed -n 's/^project(fpps VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")"
in_bare sh -ec "cd /work
  test \"\$(fpps --version)\" = 'fpps $version'
  python -c 'import fpps, sys; sys.exit(fpps.__version__ != \"$version\")'
  fpps synth --out synth --frames 6 --seed 2 >/dev/null
  python - <<'PY'
import glob, shutil
import numpy as np
from recordings import write
scans = sorted(glob.glob('synth/sequences/00/velodyne/*.bin'))
frames = [np.fromfile(s, np.float32).reshape(-1, 4) for s in scans]
write('drive.mcap', 'mcap', frames)
write('drive.bag', 'ros1', frames)
shutil.copy(scans[0], 'scan0.bin')
shutil.copy(scans[1], 'scan1.bin')
PY
  fpps odometry drive.mcap --poses poses.txt | tee odometry.txt
  grep -q '5 frames registered' odometry.txt
  test \"\$(wc -l < poses.txt)\" = 6
  fpps align | tee align.txt
  python readme_example.py
  fpps devices 2>&1 | tee devices.txt
  grep -q 'opencl: no platform or device found' devices.txt
  python - <<'PY'
import fpps
assert 'opencl: no platform or device found' in fpps.devices(), fpps.devices()
assert 'opencl' in fpps.backends() and 'xrt' not in fpps.backends(), fpps.backends()
import numpy as np
points = np.random.default_rng(1).uniform(-20, 20, (5000, 3)).astype(np.float32)
def odometry(backend):
    odo = fpps.Odometry(backend)
    odo.register(points)
    odo.register(points)
for backend in ('opencl', 'xrt'):
    for call in (lambda: fpps.align(points, points, backend=backend), lambda: odometry(backend)):
        try:
            call()
        except (RuntimeError, ValueError) as e:
            print(backend + ':', e)
        else:
            raise SystemExit(backend + ' worked without a device')
PY"
# Where a device is wanted: Debian's PoCL (a driver, no -dev package), found by the wheel's own ICD
# loader; the opencl backend then gives the cpu backend's answer, bit for bit.
in_bare apt-get install -y -q --no-install-recommends pocl-opencl-icd >/dev/null
in_bare sh -ec "cd /work
  fpps devices | tee devices.txt
  grep -q 'runs fpps kernels: yes' devices.txt
  fpps align --backend cpu --json > cpu.json
  fpps align --backend opencl --json > opencl.json
  python -c 'import json; a, b = (json.load(open(f)) for f in (\"cpu.json\", \"opencl.json\")); assert a[\"transformation\"] == b[\"transformation\"], (a, b)'"
echo "test-wheel: $(basename "$wheel") installs and runs on a bare Debian 12"
