// fpps fpga-model: size an Alveo build before a three-hour synthesis. From the
// kernel variant, the PE array's width, the compute units, the clock and the
// cloud sizes: cycles per iteration and per frame for the task kernel (the
// target streams past the PEs at one point per cycle, one pass per tile of PE
// source points), DSPs per SLR against what each offers (units alternate SLR0
// and SLR1, as the link config places them), and the on-chip memory the HLS
// wrapper declares, next to the paper's measured Alveo U50 figures. Every
// assumption is printed with the numbers. With no flags it describes the
// default build (kernels/hls/fpps_build_defaults.h): the HLS C++ kernel, which
// every Vitis from 2023.2 builds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "commands.h"
#include "fpps_build_defaults.h"
#include "validators.h"

namespace fpps::cli {

namespace {
// A compute unit's floating-point operators, stage by stage, as the kernel's
// code has them; each stage is one pipelined instance but the PE array, one
// per PE. fadd counts adds and subtracts.
struct Operators {
  int fmul = 0, fadd = 0;
};
// fpps_distance2 (fpps_common.h): 3 subtracts, 3 squares, 2 adds.
constexpr Operators kPe{3, 5};
// fpps_move: 3 rows of 3 products and 3 adds (the translation's included).
constexpr Operators kMove{9, 9};
// fpps_add (fpps_moments.h): 6 subtracts (source and target about the origin), 25 products (3 + 3
// scaled coordinates, 9 cross terms and their 9 scalings, the scaled squared distance); the HLS
// C++ kernel rounds its 16 scaled values as fpps_round_even_portable does, (v + 1.5 * 2^23) - 1.5 *
// 2^23: 32 adds more (the OpenCL C kernel calls rint, in fabric).
constexpr Operators accumulateOperators(bool hls) {
  return {25, 6 + (hls ? 32 : 0)};
}
// UG1399's fp32 cores at Vitis HLS's default implementations: a multiplier takes 3 DSP48E2, an
// adder 2 (fulldsp).
constexpr int kDspPerFmul = 3, kDspPerFadd = 2;
constexpr int dspOf(Operators o) {
  return o.fmul * kDspPerFmul + o.fadd * kDspPerFadd;
}

struct ModelFlags {
  int pe = FPPS_DEFAULT_PE, iterations = 50, dsp_per_pe = dspOf(kPe), pipeline_depth = 120, record_cycles = 8,
      cu = FPPS_DEFAULT_CU;
  double clock_mhz = FPPS_DEFAULT_CLOCK_MHZ;
  std::size_t source = 4096, target = 122000, max_target = FPPS_DEFAULT_MAX_TARGET;
  std::string variant = "hls";
};

// XCU50: 5952 DSP48E2, half in each of its two SLRs, less the 10 % UG1393
// tells to leave to the platform's infrastructure and routing.
constexpr int kSlrDsp = 5952 / 2 * 9 / 10;
constexpr int kUram = 640, kBram36 = 1344;
}  // namespace

Verb addFpgaModel(CLI::App& app) {
  auto f = std::make_shared<ModelFlags>();
  CLI::App* cmd = app.add_subcommand("fpga-model", "expected cycles, latency and resources of an Alveo build");
  cmd->add_option("--variant", f->variant,
                  "kernel: hls (the HLS C++ wrapper, target copied on chip: what Vitis 2023.2 and later build; "
                  "default) or opencl (the OpenCL C task, target streamed from HBM; Vitis before 2023.2)")
      ->check(CLI::IsMember({"opencl", "hls"}));
  cmd->add_option("--pe", f->pe, "PE array width (FPPS_XCLBIN_PE)")->check(CLI::Range(1, 4096));
  cmd->add_option("--cu", f->cu, "compute units (FPPS_XCLBIN_CU), the source split across them")
      ->check(CLI::Range(1, 4));
  cmd->add_option("--clock", f->clock_mhz, "kernel clock in MHz")->check(CLI::Range(50.0, 700.0));
  cmd->add_option("--source", f->source, "source points")->check(Positive);
  cmd->add_option("--target", f->target, "target points")->check(Positive);
  cmd->add_option("--max-target", f->max_target, "hls: on-chip target capacity (FPPS_MAX_TARGET)")->check(Positive);
  cmd->add_option("--iterations", f->iterations, "ICP iterations per frame")->check(Positive);
  cmd->add_option("--dsp-per-pe", f->dsp_per_pe,
                  "DSPs per fp32 distance PE (19: 3 fmul x 3 + 5 fadd x 2, UG1399's defaults; 9 with its adders in "
                  "fabric)")
      ->check(Positive);
  cmd->add_option("--record-cycles", f->record_cycles,
                  "cycles per source point to record and accumulate a tile (its 64-bit sums carry from point to point)")
      ->check(Positive);
  return {cmd, [f]() {
            const bool hls = f->variant == "hls";
            const double sources = std::ceil(double(f->source) / f->cu);  // per compute unit
            const double tiles = std::ceil(sources / f->pe);
            const double padded = std::ceil(double(f->target) / 16) * 16;
            // Per tile: PE source loads, the target stream and its register chain's drain (PE - 1), the
            // pipeline drain, the tile's record loop; the HLS wrapper first copies the target on chip,
            // once per call.
            const double cycles =
                tiles * (f->pe + padded + (f->pe - 1) + f->pipeline_depth + double(f->record_cycles) * f->pe) +
                (hls ? padded : 0.0);
            const double ms = cycles / (f->clock_mhz * 1e3);
            const double pairs = double(f->source) * double(f->target);
            const Operators accumulate = accumulateOperators(hls);
            const int unit_dsp = f->pe * f->dsp_per_pe + dspOf(kMove) + dspOf(accumulate);
            const int slr_dsp[2] = {unit_dsp * ((f->cu + 1) / 2), unit_dsp * (f->cu / 2)};  // units alternate SLRs
            std::printf(
                "fpps FPGA model: %s kernel, %d compute unit%s of %d PEs at %.0f MHz, %zu source x %zu target "
                "points\n",
                f->variant.c_str(), f->cu, f->cu > 1 ? "s" : "", f->pe, f->clock_mhz, f->source, f->target);
            std::printf(
                "  assumes               II = 1 on the target stream at the given clock (check both in the "
                "v++ reports), %d-cycle pipeline, %d cycles per recorded point, %d DSPs per PE\n",
                f->pipeline_depth, f->record_cycles, f->dsp_per_pe);
            std::printf("  cycles per iteration  %.3g per unit (%.0f tiles x (%.0f target points + overheads)%s)\n",
                        cycles, tiles, padded, hls ? " + the on-chip copy" : "");
            std::printf("  time per iteration    %.2f ms  (%.1f G pairs/s)\n", ms, pairs / ms / 1e6);
            std::printf("  time per frame        %.1f ms at %d iterations (+ host transfers, SVD on the host)\n",
                        ms * f->iterations, f->iterations);
            std::printf(
                "  fp32 operators        per unit: %d PEs x (%d fmul + %d fadd), transform %d fmul + %d fadd, "
                "accumulate %d fmul + %d fadd%s\n",
                f->pe, kPe.fmul, kPe.fadd, kMove.fmul, kMove.fadd, accumulate.fmul, accumulate.fadd,
                hls ? " (its rounding's included)" : " (+ 16 rint in fabric)");
            std::printf(
                "  DSPs                  per unit %d = %d PEs x %d + transform %d + accumulate %d (UG1399: fmul %d, "
                "fadd %d); SLR0 ~%d (%.0f %%), SLR1 ~%d (%.0f %%) of ~%d each (units alternate SLRs; the paper "
                "used 2384)\n",
                unit_dsp, f->pe, f->dsp_per_pe, dspOf(kMove), dspOf(accumulate), kDspPerFmul, kDspPerFadd, slr_dsp[0],
                100.0 * slr_dsp[0] / kSlrDsp, slr_dsp[1], 100.0 * slr_dsp[1] / kSlrDsp, kSlrDsp);
            if (hls) {
              // Three 32-bit arrays of the capacity, as declared: one URAM288 (4096 x 72 bits) per 4096 floats.
              const double arrays = 3.0 * double(f->max_target) * 4, uram = 3 * std::ceil(f->max_target / 4096.0);
              const double bram = 3 * std::ceil(f->max_target / 1024.0);  // BRAM36 as 1024 x 36 bits
              std::printf(
                  "  target on chip        3 arrays of %zu floats (FPPS_MAX_TARGET), %.2f MB a unit: %.0f URAM288 "
                  "(or %.0f BRAM36) a unit, %.0f of the device's %d URAM288 (or %.0f of %d BRAM36) for %d unit%s\n",
                  f->max_target, arrays / 1e6, uram, bram, uram * f->cu, kUram, bram * f->cu, kBram36, f->cu,
                  f->cu > 1 ? "s" : "");
              if (f->target > f->max_target)
                std::printf(
                    "  WARNING: the target exceeds the on-chip capacity: the card refuses it; raise "
                    "--max-target (FPPS_MAX_TARGET) or use the opencl variant\n");
            } else {
              std::printf(
                  "  target                in HBM (its own pseudo-channels per unit), streamed once per "
                  "tile: %.2f MB\n",
                  padded * 12 / 1e6);
            }
            std::printf("  the paper (U50, PCL baseline 1.4-8.6 s/frame): 136-537 ms per frame, 2384 DSPs, 613 BRAM\n");
            if (slr_dsp[0] > kSlrDsp || slr_dsp[1] > kSlrDsp)
              std::printf("  WARNING: more DSPs than an SLR offers; lower --pe (FPPS_XCLBIN_PE)\n");
            else if (std::max(slr_dsp[0], slr_dsp[1]) > kSlrDsp * 8 / 10)
              std::printf(
                  "  NOTE: over 80 %% of an SLR's DSPs: routing at %.0f MHz is doubtful; check the timing report\n",
                  f->clock_mhz);
            return 0;
          }};
}

}  // namespace fpps::cli
