#!/usr/bin/env bash
# Stands in for Vitis's v++ in tests of the xclbin build graph. It accepts
# only what fpps's build should pass - a U50 platform, the nn_accumulate
# kernel, config files whose sections and keys v++ knows, existing inputs -
# and rejects anything else, as v++ would; then it records its arguments and
# creates the file named by -o.
set -u
if [ "${1:-}" = --version ]; then  # v++'s banner; FPPS_FAKE_VPP_VERSION picks the release
  echo "****** v++ v${FPPS_FAKE_VPP_VERSION:-2022.2} (64-bit)"
  echo "  **** SW Build 0000000 on 2023-10-19-02:20:26"
  exit 0
fi
echo "v++ $*" >> "${FPPS_FAKE_VPP_LOG:-/tmp/vpp.log}" 2>/dev/null || true
die() { echo "fake v++: $*" >&2; exit 1; }

buffers="source|tx|ty|tz|partials|best_index|best_dist"
check_config() {  # the keys v++ reads from the sections fpps writes
  [ -f "$1" ] || die "--config: no file '$1'"
  local section="" line key value
  while IFS= read -r line || [ -n "$line" ]; do
    line="${line%%#*}"
    line="$(echo "$line" | tr -d '[:space:]')"
    [ -z "$line" ] && continue
    if [[ "$line" =~ ^\[([a-z]+)\]$ ]]; then section="${BASH_REMATCH[1]}"; continue; fi
    key="${line%%=*}" value="${line#*=}"
    case "$section:$key" in
      connectivity:nk) [[ "$value" =~ ^nn_accumulate:[0-9]+$ ]] || die "$1: nk=$value" ;;
      connectivity:sp) [[ "$value" =~ ^nn_accumulate_[0-9]+\.($buffers):HBM\[[0-9]+\]$ ]] || die "$1: sp=$value" ;;
      connectivity:slr) [[ "$value" =~ ^nn_accumulate_[0-9]+:SLR[01]$ ]] || die "$1: slr=$value" ;;
      hls:pre_tcl) [ -f "$value" ] || die "$1: pre_tcl: no file '$value'" ;;
      *) die "$1: unknown key '$key' in section [$section]" ;;
    esac
  done < "$1"
}

mode="" out="" target="" platform="" kernel="" inputs=0 hls_clock=0
while [ $# -gt 0 ]; do
  case "$1" in
    -c | -l) [ -z "$mode" ] || die "both -c and -l"; mode="$1"; shift ;;
    -t) [[ "${2:-}" =~ ^(sw_emu|hw_emu|hw)$ ]] || die "-t: unknown target '${2:-}'"; target="$2"; shift 2 ;;
    --platform) [[ "${2:-}" =~ ^xilinx_u50_ ]] || die "--platform: not a U50 platform: '${2:-}'"; platform="$2"; shift 2 ;;
    -k) [ "${2:-}" = nn_accumulate ] || die "-k: unknown kernel '${2:-}'"; kernel="$2"; shift 2 ;;
    --config) check_config "${2:-}"; shift 2 ;;
    -I) [ -d "${2:-}" ] || die "-I: no directory '${2:-}'"; shift 2 ;;
    -D) [[ "${2:-}" =~ ^FPPS_(TASK|FPGA|PE|MAX_TARGET)=[0-9]+$ ]] || die "-D: unexpected '${2:-}'"; shift 2 ;;
    --temp_dir) [ -n "${2:-}" ] || die "--temp_dir: no folder"; shift 2 ;;
    --kernel_frequency) [[ "${2:-}" =~ ^0:[0-9]+$ ]] || die "--kernel_frequency: '${2:-}'"; shift 2 ;;
    --hls.clock) [[ "${2:-}" =~ ^[0-9]{6,}:nn_accumulate$ ]] || die "--hls.clock: '${2:-}' (Hz:kernel)"; hls_clock=1; shift 2 ;;
    -o) out="${2:-}"; shift 2 ;;
    -*) die "unknown option '$1'" ;;
    *) [ -f "$1" ] || die "no input file '$1'"; inputs=$((inputs + 1)); shift ;;
  esac
done
[ -n "$mode" ] && [ -n "$target" ] && [ -n "$platform" ] && [ -n "$out" ] || die "needs -c or -l, -t, --platform and -o"
[ "$mode" = -l ] || [ -n "$kernel" ] || die "-c needs -k"
[ "$mode" = -c ] || [ "$hls_clock" = 0 ] || die "--hls.clock belongs to -c"
[ "$inputs" -eq 1 ] || die "expected one input file, got $inputs"
mkdir -p "$(dirname "$out")" && echo fake > "$out"
