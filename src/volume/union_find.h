// Disjoint sets (union-find) over the indices 0 … n − 1, with path halving. Roots are linked either as the
// caller says (link: a merge tree keeps the root it grows) or the larger root under the smaller (unite),
// which keeps parent[x] <= x: then several threads may unite at once without locks
// (concurrent_unite: one compare-and-swap per link), and one forward sweep over the parents numbers the
// sets in index order (set_numbers).
#pragma once

#include <atomic>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace ivorybill::volume {

class UnionFind {
 public:
  UnionFind() = default;
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::uint32_t{0}); }

  std::size_t size() const { return parent_.size(); }
  // A new singleton set; returns its index.
  std::uint32_t add() {
    parent_.push_back(static_cast<std::uint32_t>(parent_.size()));
    return parent_.back();
  }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  // Hangs root `child` under root `parent`.
  void link(std::uint32_t child, std::uint32_t parent) { parent_[child] = parent; }
  // Joins the sets of a and b under the smaller root; returns that root.
  std::uint32_t unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return a;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
    return b;
  }

  // Thread-safe find and unite; they may run together with each other, not with the others above.
  std::uint32_t concurrent_find(std::uint32_t x) const {
    for (;;) {
      std::uint32_t p = ref(x).load(std::memory_order_relaxed);
      if (p == x) return x;
      std::uint32_t gp = ref(p).load(std::memory_order_relaxed);
      if (gp != p) ref(x).compare_exchange_weak(p, gp, std::memory_order_relaxed);
      x = gp;
    }
  }
  void concurrent_unite(std::uint32_t a, std::uint32_t b) const {
    for (;;) {
      a = concurrent_find(a);
      b = concurrent_find(b);
      if (a == b) return;
      if (a < b) std::swap(a, b);  // link the larger root a under b
      std::uint32_t expected = a;
      if (ref(a).compare_exchange_strong(expected, b, std::memory_order_relaxed)) return;
    }
  }

  // Per index its set's number, 0 … count − 1 in the order of the sets' smallest indices (the roots, when
  // only unite and concurrent_unite linked); consumes the sets. `count` receives the number of sets.
  std::vector<std::uint32_t> set_numbers(std::uint32_t& count) && {
    std::vector<std::uint32_t> out = std::move(parent_);
    count = 0;
    for (std::size_t x = 0; x < out.size(); ++x) {
      const std::uint32_t p = out[x];
      out[x] = p == static_cast<std::uint32_t>(x) ? count++ : out[p];
    }
    return out;
  }

 private:
  std::atomic_ref<std::uint32_t> ref(std::uint32_t x) const { return std::atomic_ref<std::uint32_t>(parent_[x]); }
  mutable std::vector<std::uint32_t> parent_;
};

}  // namespace ivorybill::volume
