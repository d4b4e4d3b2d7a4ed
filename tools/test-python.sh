#!/usr/bin/env bash
# The Python package as a user installs it: the portable wheel tools/build-wheel.sh writes into
# dist/ (its libraries inside; tools/test-wheel.sh then tries it on a bare Debian), pip-installed
# into a fresh virtual environment (NumPy, rosbags and pytest from PyPI), then its pytest suite,
# which compares with the C++ tool in build/ (or FPPS_CLI). Needs PyPI; the C++ build and ctest
# do not.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
export FPPS_CLI="${FPPS_CLI:-$root/build/fpps}"
bash "$root/tools/build-wheel.sh" "$root/dist"
wheel="$(ls -t "$root"/dist/fpps-*manylinux*.whl | head -n 1)"
venv="$(mktemp -d /tmp/fpps-venv.XXXXXX)"
trap 'rm -rf "$venv"' EXIT
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q "$wheel[test,examples]"
cd "$venv"  # import the installed package, not the source folder
"$venv/bin/python" -c 'import fpps; print("fpps", fpps.__version__, "backends", fpps.backends())'
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/python/tests"
