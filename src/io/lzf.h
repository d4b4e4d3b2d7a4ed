#pragma once
#include <cstddef>

namespace fpps {
// Decompresses LZF data (the codec of PCD's binary_compressed). Returns the
// number of bytes written, or 0 if the input is corrupt or does not fit.
std::size_t lzfDecompress(const char* in, std::size_t in_len, char* out, std::size_t out_len);
}  // namespace fpps
