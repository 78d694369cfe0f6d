#include "phantom/volumes.h"

#include <atomic>
#include <cmath>
#include <mutex>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace ivorybill::phantom {
namespace {

// Integer counts of cells per level and channel keep the result independent of thread scheduling.
struct Counts {
  int levels = 0, channels = 0;
  std::vector<long long> fine, coarse;  // [level * channels + channel]
  long long leaves = 0;
  Counts(int l, int c)
      : levels(l),
        channels(c),
        fine(static_cast<std::size_t>((l + 1) * c), 0),
        coarse(static_cast<std::size_t>((l + 1) * c), 0) {}
};

// Channels: 0..5 tissue labels (0 = pneumatic cavity air inside skin), 6 skin, 7 bone outer, 8+id bones.
void add(std::vector<long long>& v, int channels, int level, const PointInfo& info) {
  long long* row = v.data() + static_cast<std::size_t>(level) * channels;
  const int t = static_cast<int>(info.tissue);
  if (t != 0 || info.inside_skin) row[t] += 1;
  if (info.inside_skin) row[6] += 1;
  if (info.inside_bone) row[7] += 1;
  if (info.bone_id != 0) row[8 + info.bone_id] += 1;
}

struct Integrator {
  const PartSet& set;
  int max_level;  // leaves are at level max_level (root = 0)

  void cell(const glm::dvec3& c, double half, int level, const std::vector<int>& in, Counts& out,
            bool coarse_done) const {
    const double r = half * std::sqrt(3.0);
    std::vector<int> cand;
    cand.reserve(in.size());
    const bool uniform = set.prune(in, c, r, cand);
    if (cand.empty()) return;  // air
    if (uniform || level == max_level) {
      const PointInfo info = set.evaluate(cand, c);
      add(out.fine, out.channels, level, info);
      if (!coarse_done) add(out.coarse, out.channels, level, info);
      if (level == max_level) ++out.leaves;
      return;
    }
    bool done = coarse_done;
    if (level == max_level - 1) {  // the coarse estimate stops here
      add(out.coarse, out.channels, level, set.evaluate(cand, c));
      done = true;
    }
    const double q = half * 0.5;
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 cc = c + glm::dvec3((k & 1) ? q : -q, (k & 2) ? q : -q, (k & 4) ? q : -q);
      cell(cc, q, level + 1, cand, out, done);
    }
  }
};

}  // namespace

TissueVolumes integrate_volumes(const PartSet& parts, int max_bone_id, const VolumeIntegrationOptions& o,
                                const ProgressCallback& progress) {
  if (!(o.leaf_mm > 0.0) || o.levels < 1 || o.levels > 12)
    throw ConfigError("volume integration: leaf_mm must be > 0 and levels in 1..12");
  const double root = o.leaf_mm * std::pow(2.0, o.levels);
  // Root cells are anchored at LPS (0, 0, 0), not at the parts' bounds, so the lattice (and hence the
  // result, to within the integration error) does not move when optional parts are added.
  const Aabb bounds = parts.bounds();
  const glm::dvec3 first = glm::floor(bounds.lo / root), last = glm::ceil(bounds.hi / root);
  const Aabb box{first * root, last * root};
  const std::array<long long, 3> n = {static_cast<long long>(last.x - first.x),
                                      static_cast<long long>(last.y - first.y),
                                      static_cast<long long>(last.z - first.z)};
  const long long cells = n[0] * n[1] * n[2];
  const int channels = 8 + max_bone_id + 1;
  std::vector<Counts> slab_counts(static_cast<std::size_t>(n[2]), Counts(o.levels, channels));
  const Integrator integ{parts, o.levels};
  std::mutex m;
  long long done = 0;  // guarded by the mutex below
  tbb::parallel_for(tbb::blocked_range<long long>(0, cells, 1), [&](const tbb::blocked_range<long long>& range) {
    std::vector<int> cand;
    for (long long idx = range.begin(); idx != range.end(); ++idx) {
      const long long i = idx % n[0], j = (idx / n[0]) % n[1], k = idx / (n[0] * n[1]);
      const glm::dvec3 lo = box.lo + root * glm::dvec3(i, j, k);
      Aabb cb{lo, lo + glm::dvec3(root)};
      cand.clear();
      parts.overlapping(cb, cand);
      Counts local(o.levels, channels);
      if (!cand.empty()) integ.cell(lo + glm::dvec3(root * 0.5), root * 0.5, 0, cand, local, false);
      // Integer sums per cell are order-independent; slabs are only a way to avoid a lock per cell.
      {
        std::lock_guard<std::mutex> lock(m);
        Counts& s = slab_counts[static_cast<std::size_t>(k)];
        for (std::size_t q = 0; q < s.fine.size(); ++q) {
          s.fine[q] += local.fine[q];
          s.coarse[q] += local.coarse[q];
        }
        s.leaves += local.leaves;
        ++done;
        if (progress && done % 256 == 0)
          report_progress(progress, "integrating truth volumes", static_cast<double>(done) / cells);
      }
    }
  });

  TissueVolumes v;
  v.leaf_mm = o.leaf_mm;
  v.per_bone.assign(static_cast<std::size_t>(max_bone_id) + 1, 0.0);
  for (const Counts& s : slab_counts) {
    v.leaf_cells += s.leaves;
    for (int level = 0; level <= o.levels; ++level) {
      const double edge = root / std::pow(2.0, level);
      const double cv = edge * edge * edge;
      const long long* f = s.fine.data() + static_cast<std::size_t>(level) * channels;
      const long long* c = s.coarse.data() + static_cast<std::size_t>(level) * channels;
      for (int t = 0; t < tissue_count; ++t) {
        v.tissue[t] += f[t] * cv;
        v.tissue_coarse[t] += c[t] * cv;
      }
      v.skin_enclosed += f[6] * cv;
      v.bone_enclosed += f[7] * cv;
      v.skin_enclosed_coarse += c[6] * cv;
      v.bone_enclosed_coarse += c[7] * cv;
      for (int b = 1; b <= max_bone_id; ++b) v.per_bone[b] += f[8 + b] * cv;
    }
  }
  return v;
}

}  // namespace ivorybill::phantom
