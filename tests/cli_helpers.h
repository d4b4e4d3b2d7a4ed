#pragma once
// Runs the fpps command line and captures its output and exit status.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fpps::test {

struct CliResult {
  int status = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One column of a CSV file with a header row, by name; empty if it has none.
inline std::vector<std::string> csvColumn(const std::string& path, const std::string& name) {
  std::istringstream lines(slurp(path));
  std::string line, cell;
  std::getline(lines, line);
  std::istringstream header(line);
  std::size_t at = 0;
  while (std::getline(header, cell, ',') && cell != name) ++at;
  std::vector<std::string> column;
  if (cell != name) return column;
  while (std::getline(lines, line)) {
    std::istringstream cells(line);
    for (std::size_t c = 0; c <= at; ++c) std::getline(cells, cell, ',');
    column.push_back(cell);
  }
  return column;
}

inline CliResult runCli(const std::string& args) {
  static int counter = 0;
  // ctest runs test cases in parallel processes: the pid keeps their files apart.
  const std::string base =
      ::testing::TempDir() + "fpps_cli_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
  const std::string cmd = std::string(FPPS_CLI_PATH) + " " + args + " >" + base + ".out 2>" + base + ".err";
  const int raw = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  return r;
}

}  // namespace fpps::test
