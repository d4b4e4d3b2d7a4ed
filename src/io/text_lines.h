#pragma once
// Small helpers shared by the header parsers (PCD, PLY, matrices, KITTI text).
#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

namespace fpps::text {

inline std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Reads the next '\n'-terminated line starting at `pos` (which is advanced);
// false at the end of the bytes. A trailing '\r' is dropped.
inline bool nextLine(const std::string& bytes, std::size_t& pos, std::string& line) {
  if (pos >= bytes.size()) return false;
  std::size_t end = bytes.find('\n', pos);
  if (end == std::string::npos) end = bytes.size();
  line.assign(bytes, pos, end - pos);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  pos = end + 1;
  return true;
}

// Strict number parsing: the whole word must be a number.
bool parseDouble(const std::string& word, double& out);
bool parseSize(const std::string& word, std::size_t& out);

}  // namespace fpps::text
