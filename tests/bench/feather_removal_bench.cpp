// Feather removal on a phantom written by `ivorybill phantom --feathers` (any preset), scored against its
// tissue labels as tests/volume/thin_structure_phantom_slow_test.cpp scores the sample preset: the skin mask
// (suggested air/tissue threshold, holes filled, islands below 50 mm³ dropped, cropped), then
// remove_thin_structures, then the share of the truth's feather voxels left in the mask and of its patagium
// kept. Reading the files lets the thesis preset be scored without making it again each time.
//
//   feather_removal_bench PHANTOM_DIR [option=value ...]   (fields of ThinStructureOptions listed below;
//                                                           booleans as true/false)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "io/nrrd.h"
#include "phantom/model.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/fill_holes.h"
#include "volume/mask_overlap.h"
#include "volume/thin_structure_removal.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

int main(int argc, char** argv) {
  using namespace ivorybill;
  using phantom::Tissue;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PHANTOM_DIR [option=value ...]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  volume::ThinStructureOptions o;
  std::map<std::string, bool*> flags = {{"second_pass", &o.second_pass},
                                        {"peel_body_shell", &o.peel_body_shell},
                                        {"fill_sheet_gaps", &o.fill_sheet_gaps}};
  std::map<std::string, double*> numbers = {{"min_thickness_mm", &o.min_thickness_mm},
                                            {"grow_max_thickness_mm", &o.grow_max_thickness_mm},
                                            {"rod_max_thickness_mm", &o.rod_max_thickness_mm},
                                            {"low_fill_fraction", &o.low_fill_fraction},
                                            {"sheet_max_thickness_mm", &o.sheet_max_thickness_mm},
                                            {"stack_min_thickness_mm", &o.stack_min_thickness_mm},
                                            {"min_attachment_mm2", &o.min_attachment_mm2},
                                            {"max_attached_fraction", &o.max_attached_fraction},
                                            {"gap_min_fill_fraction", &o.gap_min_fill_fraction},
                                            {"min_island_mm3", &o.min_island_mm3},
                                            {"window_mm", &o.window_mm}};
  for (int a = 2; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto eq = arg.find('=');
    const std::string key = arg.substr(0, eq);
    if (eq == std::string::npos || (!numbers.count(key) && !flags.count(key))) {
      std::fprintf(stderr, "unknown option %s\n", arg.c_str());
      return 2;
    }
    if (flags.count(key))
      *flags[key] = arg.substr(eq + 1) == "true";
    else
      *numbers[key] = std::atof(arg.substr(eq + 1).c_str());
  }

  double t = now();
  const io::ReadResult ct = io::read_nrrd(dir / "ct.nrrd");
  const LabelMap tissue_full = io::read_label_map(dir / "labels_tissue.nrrd");
  const double read_s = now() - t;
  const volume::ThresholdSuggestion th = volume::suggest_thresholds(ct.volume, volume::ThresholdSuggestionOptions{});
  LabelMap full = volume::threshold_mask(ct.volume, th.air_tissue_hu);
  volume::fill_holes(full);
  volume::remove_small_components(full, 50);
  const volume::IndexBox box = *volume::nonzero_bounds(full, 2);
  LabelMap mask = volume::crop(full, box);
  const LabelMap before = mask;
  const LabelMap tissue = volume::crop(tissue_full, box);
  // The truth skin: soft tissue, bone, patagium and metal with the cavities they enclose (feathers outside).
  LabelMap truth_full = tissue_full;
  for (auto& v : truth_full.voxels) {
    const auto t = static_cast<Tissue>(v);
    v = t == Tissue::soft_tissue || t == Tissue::bone || t == Tissue::patagium || t == Tissue::metal;
  }
  volume::fill_holes(truth_full);
  const LabelMap truth = volume::crop(truth_full, box);
  auto dice = [&](const LabelMap& m) { return volume::dice_coefficient(m, truth); };
  auto fraction_in = [&](const LabelMap& m, Tissue label) {
    return volume::fraction_of_label_in(m, tissue, static_cast<std::uint8_t>(label));
  };

  o.air_hu = th.air_peak_hu;
  o.tissue_hu = th.tissue_peak_hu;
  t = now();
  const volume::ThinStructureResult r = volume::remove_thin_structures(ct.volume, mask, o);
  const double removal_s = now() - t;
  const auto& g = ct.volume.geometry;
  std::printf(
      "{\"dims\": [%lld, %lld, %lld], \"spacing_mm\": [%.4f, %.4f, %.4f], \"dice_before\": %.4f, "
      "\"dice_after\": %.4f, \"feather_left_before\": %.4f, "
      "\"feather_left\": %.4f, \"patagium_before\": %.4f, \"patagium_kept\": %.4f, \"read_s\": %.2f, "
      "\"removal_s\": %.2f, \"removal\": %s}\n",
      static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]), static_cast<long long>(g.dims[2]),
      g.spacing.x, g.spacing.y, g.spacing.z, dice(before), dice(mask), fraction_in(before, Tissue::feather),
      fraction_in(mask, Tissue::feather), fraction_in(before, Tissue::patagium), fraction_in(mask, Tissue::patagium),
      read_s, removal_s, r.to_json().dump().c_str());
  return 0;
}
