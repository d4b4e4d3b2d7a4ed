// fpps: point-cloud registration on OpenCL devices, FPGAs and the CPU.
#include <iostream>
#include <string>

#include "commands.h"
#include "fpps/version.h"

int main(int argc, char** argv) {
  CLI::App app{"fpps: ICP point-cloud registration (PCL-compatible) on OpenCL devices and the CPU"};
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("fpps ") + fpps::version());
  const std::vector<fpps::cli::Verb> verbs = {
      fpps::cli::addOdometry(app),  fpps::cli::addAlign(app), fpps::cli::addDevices(app),
      fpps::cli::addSynth(app),     fpps::cli::addEval(app),  fpps::cli::addBench(app),
      fpps::cli::addFpgaModel(app), fpps::cli::addMap(app),   fpps::cli::addLocalize(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;  // usage error
  }
  try {
    const auto chosen = app.get_subcommands();
    for (const auto& v : verbs)
      if (!chosen.empty() && v.command == chosen[0]) return v.run();
    return verbs[0].run();  // no verb: the main job, odometry on a synthetic sequence
  } catch (const CLI::ParseError& e) {
    std::cerr << "fpps: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    const std::string what = e.what();  // the library's messages start "fpps: " too
    std::cerr << "fpps: error: " << (what.rfind("fpps: ", 0) == 0 ? what.substr(6) : what) << "\n";
    return 1;
  }
}
