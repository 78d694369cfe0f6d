#include "volume/fill_holes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cstring>

#include "volume/connected_components.h"

namespace ivorybill::volume {

std::int64_t fill_holes(LabelMap& mask, const ProgressCallback& progress) {
  // Background runs, 6-connected; a component is outside if any of its runs touches a face of the volume.
  const RunLabelling l = label_runs(mask, false, Connectivity::faces6, sub_progress(progress, 0, 0.8));
  const std::int64_t ni = mask.geometry.dims[0];
  const std::vector<std::uint8_t> outside = border_components(l);
  const std::int64_t filled = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, l.nk), std::int64_t{0},
      [&](const tbb::blocked_range<std::int64_t>& range, std::int64_t sum) {
        for (std::int64_t k = range.begin(); k != range.end(); ++k)
          for (std::int64_t row = k * l.nj; row < (k + 1) * l.nj; ++row)
            for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r)
              if (!outside[l.component[r]]) {
                const VoxelRun& run = l.runs[r];
                std::memset(mask.voxels.data() + row * ni + run.i0, 1, static_cast<std::size_t>(run.i1 - run.i0));
                sum += run.i1 - run.i0;
              }
        return sum;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; });
  report_progress(progress, "fill holes", 1.0);
  return filled;
}

}  // namespace ivorybill::volume
