#include "text_lines.h"

#include <cerrno>
#include <cstdlib>

namespace fpps::text {

bool parseDouble(const std::string& word, double& out) {
  if (word.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(word.c_str(), &end);
  return end == word.c_str() + word.size() && errno != ERANGE;
}

bool parseSize(const std::string& word, std::size_t& out) {
  if (word.empty() || word[0] == '-' || word[0] == '+') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(word.c_str(), &end, 10);
  if (end != word.c_str() + word.size() || errno == ERANGE) return false;
  out = static_cast<std::size_t>(v);
  return true;
}

}  // namespace fpps::text
