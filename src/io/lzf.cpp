#include "lzf.h"

namespace fpps {

// Each control byte c is a literal run (c < 32: c + 1 bytes follow) or a
// back-reference of length (c >> 5) + 2 (7 means: add the next byte) to
// offset ((c & 31) << 8 | next byte) + 1 behind the output position.
std::size_t lzfDecompress(const char* in_signed, std::size_t in_len, char* out, std::size_t out_len) {
  const auto* in = reinterpret_cast<const unsigned char*>(in_signed);
  std::size_t ip = 0, op = 0;
  while (ip < in_len) {
    std::size_t ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1;
      if (run > in_len - ip || run > out_len - op) return 0;
      for (std::size_t k = 0; k < run; ++k) out[op++] = static_cast<char>(in[ip++]);
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_len) return 0;
      len += in[ip++];
    }
    if (ip >= in_len) return 0;
    const std::size_t back = ((ctrl & 31) << 8) + in[ip++] + 1;
    len += 2;
    if (back > op || len > out_len - op) return 0;
    for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
  }
  return op;
}

}  // namespace fpps
