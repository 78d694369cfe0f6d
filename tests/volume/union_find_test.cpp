#include "volume/union_find.h"

#include <tbb/parallel_for.h>

#include <gtest/gtest.h>

namespace ivorybill::volume {
namespace {

TEST(UnionFind, UniteKeepsTheSmallerRootAndNumbersSetsInIndexOrder) {
  UnionFind uf(6);
  EXPECT_EQ(uf.unite(4, 1), 1u);
  EXPECT_EQ(uf.unite(5, 4), 1u);
  EXPECT_EQ(uf.unite(3, 2), 2u);
  EXPECT_EQ(uf.find(5), 1u);
  EXPECT_NE(uf.find(0), uf.find(2));
  std::uint32_t count = 0;
  const std::vector<std::uint32_t> n = std::move(uf).set_numbers(count);
  EXPECT_EQ(count, 3u);
  EXPECT_EQ(n, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 1}));
}

TEST(UnionFind, LinkHangsTheGivenRoot) {
  UnionFind uf;
  for (int i = 0; i < 3; ++i) uf.add();
  uf.link(0, 2);  // a merge tree keeps the root it grows, whatever its index
  EXPECT_EQ(uf.find(0), 2u);
  EXPECT_EQ(uf.size(), 3u);
}

TEST(UnionFind, ConcurrentUniteJoinsAChainFromManyThreads) {
  constexpr std::uint32_t n = 100000;
  UnionFind uf(n);
  tbb::parallel_for(std::uint32_t{1}, n, [&](std::uint32_t i) {
    if (i % 1000 != 0) uf.concurrent_unite(i, i - 1);  // 100 chains of 1000
  });
  std::uint32_t count = 0;
  const std::vector<std::uint32_t> sets = std::move(uf).set_numbers(count);
  EXPECT_EQ(count, 100u);
  EXPECT_EQ(sets[999], 0u);
  EXPECT_EQ(sets[1000], 1u);
  EXPECT_EQ(sets[n - 1], 99u);
}

}  // namespace
}  // namespace ivorybill::volume
