// fpps fpga-model: size an Alveo build before a three-hour synthesis. From the
// PE array's width, the clock and the cloud sizes: cycles per iteration and
// per frame for the task kernel (the target streams past the PEs at one point
// per cycle, one pass per tile of PE source points), DSPs and on-chip memory,
// next to the paper's measured Alveo U50 figures.
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "validators.h"

namespace fpps::cli {

namespace {
struct ModelFlags {
  int pe = 16, iterations = 50, dsp_per_pe = 19, pipeline_depth = 120;
  double clock_mhz = 300;
  std::size_t source = 4096, target = 122000;
};
}  // namespace

Verb addFpgaModel(CLI::App& app) {
  auto f = std::make_shared<ModelFlags>();
  CLI::App* cmd = app.add_subcommand("fpga-model", "expected cycles, latency and resources of an Alveo build");
  cmd->add_option("--pe", f->pe, "PE array width (FPPS_XCLBIN_PE)")->check(CLI::Range(1, 4096));
  cmd->add_option("--clock", f->clock_mhz, "kernel clock in MHz")->check(CLI::Range(50.0, 700.0));
  cmd->add_option("--source", f->source, "source points")->check(Positive);
  cmd->add_option("--target", f->target, "target points")->check(Positive);
  cmd->add_option("--iterations", f->iterations, "ICP iterations per frame")->check(Positive);
  cmd->add_option("--dsp-per-pe", f->dsp_per_pe, "DSPs per fp32 distance PE (9 with LUT adders, 19 all-DSP)")
      ->check(Positive);
  return {cmd, [f]() {
            const double tiles = std::ceil(double(f->source) / f->pe);
            const double padded = std::ceil(double(f->target) / 16) * 16;
            // Per tile: PE source loads, the target stream, the pipeline drain, PE results accumulated.
            const double cycles = tiles * (f->pe + padded + f->pipeline_depth + 2.0 * f->pe);
            const double ms = cycles / (f->clock_mhz * 1e3);
            const double pairs = double(f->source) * double(f->target);
            const int dsp = f->pe * f->dsp_per_pe + 40;  // + the accumulator's multipliers
            const double bytes = padded * 12, uram = std::ceil(bytes / (4096.0 * 9)), bram = std::ceil(bytes / 4608.0);
            std::printf("fpps FPGA model: %d PEs at %.0f MHz, %zu source x %zu target points\n", f->pe, f->clock_mhz,
                        f->source, f->target);
            std::printf("  cycles per iteration  %.3g (%.0f tiles x (%.0f target points + overheads))\n", cycles, tiles,
                        padded);
            std::printf("  time per iteration    %.2f ms  (%.1f G pairs/s)\n", ms, pairs / ms / 1e6);
            std::printf("  time per frame        %.1f ms at %d iterations (+ host transfers, SVD on the host)\n",
                        ms * f->iterations, f->iterations);
            std::printf("  DSPs                  ~%d of 5952 (U50), the paper used 2384\n", dsp);
            std::printf("  target on chip        %.2f MB: %.0f URAM288 (of 640) or %.0f BRAM36 (of 1344)\n",
                        bytes / 1e6, uram, bram);
            std::printf("  the paper (U50, PCL baseline 1.4-8.6 s/frame): 136-537 ms per frame, 2384 DSPs, 613 BRAM\n");
            if (dsp > 5952) std::printf("  WARNING: more DSPs than the U50 has; lower --pe\n");
            return 0;
          }};
}

}  // namespace fpps::cli
