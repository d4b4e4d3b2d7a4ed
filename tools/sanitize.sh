#!/usr/bin/env bash
# Builds fpps and its tests with AddressSanitizer + UndefinedBehaviorSanitizer
# and runs the whole suite. Leak reports from inside the OpenCL runtime
# (ocl-icd, PoCL and its LLVM, which keep compiler state for the process's
# lifetime) are suppressed by tools/lsan.supp; fpps's own code is not.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-asan
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# -O1 -g1 (ASan's advice; line tables suffice for its reports): a third of -O2 -g's compile time.
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DFPPS_BUILD_BENCH=OFF -DFPPS_REQUIRE_OPENCL=ON \
  "-DCMAKE_CXX_FLAGS=$flags" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" >/dev/null
cmake --build "$build" -j2
# intercept_tls_get_addr=0: LeakSanitizer's scan of the dynamic TLS of dlopen'd libraries (PoCL's)
# reads a bogus range and crashes at exit after PCL's GICP and PoCL ran in one process (a tracer
# SIGSEGV, "DTLS ... at 0xc72-0x800001d74", every run of PclDropInGicp.BunnyPair; not a leak).
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:intercept_tls_get_addr=0
export LSAN_OPTIONS=suppressions=$PWD/tools/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# In the plain suite only: the installed-package test (it links uninstrumented consumers), and
# three that repeat paths shorter tests here cover (400 GICP aligns for a spread, localize runs
# over the raw drive, the PCL bench in double), a quarter of this suite's time under ASan.
slow="Covariance.GicpPredictsTheSpreadOfItsEstimates|Localizer.TheCommandReportsEveryLostFrameAndKeepsItsLine"
slow="$slow|Bench.PclInDoubleAndTheStopDecisionsApartFromPcls"
ctest --test-dir "$build" --output-on-failure -j2 --timeout 900 -E "^(InstalledPackageConsumersBuildAndRun|$slow)\$"
