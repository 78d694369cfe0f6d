// Stage `thresholds`: the air/soft-tissue and soft-tissue/bone isovalues and the display window.
// Left empty, a threshold is suggested from the volume's histogram (volume/threshold_suggestion.h says
// how); a number overrides the suggestion. Both the suggestion and the value used go into metrics.json.
#include <fmt/format.h>

#include "pipeline/stages/stages.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::pipeline::stages {

StageDefinition thresholds_stage() {
  StageDefinition s;
  s.name = "thresholds";
  s.summary = "air/tissue and tissue/bone thresholds (suggested from the histogram unless set) and the window";
  s.consumes = {"volume"};
  s.produces = {"thresholds"};
  s.options = {
      optional_number_option("air_tissue_hu", -1024, 3071, "HU", "skin isovalue; leave empty (~) for the suggestion"),
      optional_number_option("tissue_bone_hu", -1024, 3071, "HU",
                             "skeleton isovalue; leave empty (~) for the suggestion"),
      // Soft-tissue window (WL = centre, WW = width; docs/references.md, "Display window"); bone stays white.
      number_option("window_level_hu", 40, -1024, 3071, "HU", "window level (centre) for slice images"),
      number_option("window_width_hu", 1000, 1, 8192, "HU", "window width for slice images"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{1u << 20, 0}; };
  s.run = [](StageContext& c) {
    Thresholds t;
    t.window_level_hu = c.options.number("window_level_hu");
    t.window_width_hu = c.options.number("window_width_hu");
    const bool set_air = c.options.has("air_tissue_hu"), set_bone = c.options.has("tissue_bone_hu");
    if (!set_air || !set_bone) {
      volume::ThresholdSuggestion suggestion;
      try {
        suggestion =
            volume::suggest_thresholds(c.artifacts.get<Volume>("volume"), volume::ThresholdSuggestionOptions{});
      } catch (const InvalidInputError& e) {
        // A scan that is not in HU is the usual cause; the load stage can calibrate it.
        throw InvalidInputError(
            fmt::format("{} (if the scan's values are not HU, let load.calibrate calibrate them: "
                        "auto, or two points {{air: V, tissue: V}})",
                        e.what()));
      }
      c.metrics["suggested"] = suggestion.to_json();
      t.air_tissue_hu = suggestion.air_tissue_hu;
      t.tissue_bone_hu = suggestion.tissue_bone_hu;
    }
    if (set_air) t.air_tissue_hu = c.options.number("air_tissue_hu");
    if (set_bone) t.tissue_bone_hu = c.options.number("tissue_bone_hu");
    if (t.tissue_bone_hu <= t.air_tissue_hu)
      throw InvalidInputError(fmt::format("thresholds: tissue_bone_hu ({} HU) must lie above air_tissue_hu ({} HU)",
                                          t.tissue_bone_hu, t.air_tissue_hu));
    c.metrics["air_tissue_hu"] = t.air_tissue_hu;
    c.metrics["air_tissue_source"] = set_air ? "set" : "suggested";
    c.metrics["tissue_bone_hu"] = t.tissue_bone_hu;
    c.metrics["tissue_bone_source"] = set_bone ? "set" : "suggested";
    c.metrics["window"] = {{"level_hu", t.window_level_hu}, {"width_hu", t.window_width_hu}};
    c.artifacts.put("thresholds", t);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
