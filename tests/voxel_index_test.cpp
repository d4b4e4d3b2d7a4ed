// The open-addressing voxel index behind the local map and the voxel filter:
// it must agree with std::unordered_map through inserts and erases, also
// when keys collide into one probe run (erase shifts entries back).
#include "map/voxel_index.h"

#include <gtest/gtest.h>

#include <random>
#include <unordered_map>

namespace fpps {
namespace {

void expectSame(VoxelIndex& index, const std::unordered_map<std::uint64_t, std::uint32_t>& ref,
                std::uint64_t universe) {
  ASSERT_EQ(index.size(), ref.size());
  for (std::uint64_t k = 0; k < universe; ++k) {
    const auto it = ref.find(k);
    const std::uint32_t* v = index.find(k);
    if (it == ref.end()) {
      EXPECT_EQ(v, nullptr) << "key " << k << " was erased or never added";
    } else {
      ASSERT_NE(v, nullptr) << "key " << k << " lost";
      EXPECT_EQ(*v, it->second) << "key " << k;
    }
  }
}

TEST(VoxelIndex, AgreesWithUnorderedMapThroughInsertsAndErases) {
  // A small key universe in a table that grows from 16 slots: long probe
  // runs that wrap around the table's end, erased from their middle.
  for (std::uint64_t universe : {40ull, 3000ull}) {
    VoxelIndex index;
    std::unordered_map<std::uint64_t, std::uint32_t> ref;
    std::mt19937_64 rng(universe);
    for (int step = 0; step < 20000; ++step) {
      const std::uint64_t key = rng() % universe;
      if (rng() % 3) {
        const auto [value, added] = index.insert(key, std::uint32_t(step));
        const auto [it, ref_added] = ref.try_emplace(key, std::uint32_t(step));
        ASSERT_EQ(added, ref_added) << "key " << key;
        ASSERT_EQ(*value, it->second) << "an existing key keeps its value";
      } else {
        index.erase(key);
        ref.erase(key);
      }
      if (step % 997 == 0) expectSame(index, ref, universe);
    }
    expectSame(index, ref, universe);
    index.clear();
    EXPECT_EQ(index.size(), 0u);
    EXPECT_EQ(index.find(1), nullptr);
  }
}

TEST(VoxelIndex, ValuesCanBeUpdatedThroughTheirSlot) {
  VoxelIndex index;
  index.reserve(100);
  *index.insert(7, 1).first = 9;
  EXPECT_EQ(*index.find(7), 9u);
  EXPECT_FALSE(index.insert(7, 2).second);
  EXPECT_EQ(*index.find(7), 9u);
  index.erase(8);  // absent: nothing happens
  EXPECT_EQ(index.size(), 1u);
  for (std::uint32_t k = 0; k < 100000; ++k) index.insert(k, k);
  for (std::size_t room : {50000u, 10u}) {  // kept memory, then shrunk memory: empty either way
    index.clearFor(room);
    EXPECT_EQ(index.size(), 0u);
    EXPECT_EQ(index.find(7), nullptr);
    EXPECT_TRUE(index.insert(7, 3).second);
    EXPECT_EQ(*index.find(7), 3u);
  }
}

}  // namespace
}  // namespace fpps
