// fpps devices: every backend this build has and, for OpenCL, every device.
#include <iostream>

#include "commands.h"
#ifdef FPPS_HAVE_OPENCL
#include "fpps/opencl_devices.h"
#endif

namespace fpps::cli {

Verb addDevices(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("devices", "list backends and OpenCL devices");
  return {cmd, []() {
            std::cout << "backends:";
            for (const auto& n : availableBackends()) std::cout << " " << n;
            std::cout << "\n";
#ifdef FPPS_HAVE_OPENCL
            std::cout << describeOpenClDevices();
#else
            std::cout << "opencl: not built into this fpps\n";
#endif
            return 0;
          }};
}

}  // namespace fpps::cli
