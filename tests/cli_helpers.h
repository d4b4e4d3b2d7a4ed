#pragma once
// Runs the fpps command line and captures its output and exit status.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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
// One CSV line's cells, quoted ones unquoted (RFC 4180).
inline std::vector<std::string> csvCells(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"')
      cells.back() += '"', ++i;
    else if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted)
      cells.emplace_back();
    else
      cells.back() += c;
  }
  return cells;
}

inline std::vector<std::string> csvColumn(const std::string& path, const std::string& name) {
  std::istringstream lines(slurp(path));
  std::string line;
  std::getline(lines, line);
  const std::vector<std::string> header = csvCells(line);
  const auto at = std::size_t(std::find(header.begin(), header.end(), name) - header.begin());
  std::vector<std::string> column;
  if (at == header.size()) return column;
  while (std::getline(lines, line)) {
    const std::vector<std::string> cells = csvCells(line);
    column.push_back(at < cells.size() ? cells[at] : std::string());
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

// The number after `label` in the tool's output (-1 when it is not there).
inline double numberAfter(const std::string& out, const std::string& label) {
  const std::size_t at = out.find(label);
  return at == std::string::npos ? -1.0 : std::stod(out.substr(at + label.size()));
}

}  // namespace fpps::test
