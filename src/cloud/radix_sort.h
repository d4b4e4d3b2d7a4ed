#pragma once
// The stable LSD radix sort under the grid build and the spatial order: 64-bit
// items sorted by bits of their high word (a key), the low word riding along.
#include <cstdint>
#include <vector>

namespace fpps {

// A sort's working arrays, kept by its caller from call to call.
struct RadixScratch {
  std::vector<std::uint32_t> count, bucket_start;
  std::vector<std::uint64_t> sorted;
};

// Stable LSD radix sort of items by bits [skip, skip + bits) of their high
// 32 bits, in passes of at most 12 bits (4096 counters stay in L1; every
// pass is a trip through memory, the cost here), or one pass of up to
// `one_pass` bits where there are at least as many items as its counters.
// Large inputs split across threads: each counts and scatters its own
// contiguous part, in part order, so the result is the same.
// Returns whether it sorted in one pass; then w.bucket_start holds where
// each value of the sorted bits starts, and the item count.
bool radixSortByHigh(std::vector<std::uint64_t>& items, int bits, RadixScratch& w, int skip = 0, int one_pass = 12);

}  // namespace fpps
