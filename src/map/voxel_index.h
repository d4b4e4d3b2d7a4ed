#pragma once
// Voxel key -> slot, an open-addressing hash table (linear probing, erase by
// backward shift): the map's and the voxel filter's lookups, without
// std::unordered_map's node per entry (docs/performance.md#tuning-choices).
#include <cstdint>
#include <utility>
#include <vector>

namespace fpps {

class VoxelIndex {
 public:
  using Key = std::uint64_t;
  static constexpr Key kEmpty = ~Key(0);  // never a packed voxel key (those use 63 bits)

  // The value stored for `key`, inserting `value` if absent; .second: inserted.
  std::pair<std::uint32_t*, bool> insert(Key key, std::uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) grow();
    std::size_t s = slot(key);
    for (; keys_[s] != kEmpty; s = (s + 1) & mask_)
      if (keys_[s] == key) return {&values_[s], false};
    keys_[s] = key, values_[s] = value, ++size_;
    return {&values_[s], true};
  }
  std::uint32_t* find(Key key) {
    if (keys_.empty()) return nullptr;
    for (std::size_t s = slot(key); keys_[s] != kEmpty; s = (s + 1) & mask_)
      if (keys_[s] == key) return &values_[s];
    return nullptr;
  }
  void erase(Key key) {
    if (keys_.empty()) return;
    std::size_t s = slot(key);
    while (keys_[s] != key) {
      if (keys_[s] == kEmpty) return;
      s = (s + 1) & mask_;
    }
    // Shift later entries of the probe run back into the hole, so no
    // lookup ever stops early at it.
    for (std::size_t next = (s + 1) & mask_; keys_[next] != kEmpty; next = (next + 1) & mask_) {
      const std::size_t home = slot(keys_[next]);
      if (((next - home) & mask_) >= ((next - s) & mask_)) {  // home is not in (s, next]: may move to s
        keys_[s] = keys_[next], values_[s] = values_[next];
        s = next;
      }
    }
    keys_[s] = kEmpty;
    --size_;
  }
  void clear() { keys_.assign(keys_.size(), kEmpty), size_ = 0; }
  // Room for n keys without growing.
  void reserve(std::size_t n) {
    if (slotsFor(n) > keys_.size()) rehash(slotsFor(n));
  }
  // Empty, with room for about n keys: the memory held, unless far larger
  // (one huge cloud does not leave every later clear a huge fill).
  void clearFor(std::size_t n) {
    if (keys_.size() > 8 * slotsFor(n)) keys_.clear(), values_.clear();
    clear();
    reserve(n);
  }
  std::size_t size() const { return size_; }

 private:
  static std::size_t slotsFor(std::size_t n) {
    std::size_t slots = 16;
    while (slots < 2 * n) slots <<= 1;
    return slots;
  }
  // Fibonacci hashing: the product's top bits, which every bit of the key
  // reaches (a slot of its bits from 29 up would not see x, the key's top 21
  // bits, in a table under 2^14 slots: a corridor's voxels along x collide).
  std::size_t slot(Key key) const { return std::size_t((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  void grow() { rehash(keys_.empty() ? 16 : 2 * keys_.size()); }
  void rehash(std::size_t slots) {
    std::vector<Key> keys(slots, kEmpty);
    std::vector<std::uint32_t> values(slots);
    keys.swap(keys_), values.swap(values_);
    mask_ = slots - 1, size_ = 0, shift_ = 64;
    for (std::size_t s = slots; s > 1; s >>= 1) --shift_;
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] != kEmpty) insert(keys[i], values[i]);
  }
  std::vector<Key> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

}  // namespace fpps
