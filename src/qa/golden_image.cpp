#include "qa/golden_image.h"

#include <cstdlib>
#include <system_error>

#include <fmt/format.h>

#include "core/error.h"
#include "qa/png_image.h"

namespace ivorybill::qa {

namespace fs = std::filesystem;

std::string GoldenOptions::validate() const {
  if (channel_tolerance < 0 || channel_tolerance > 255)
    return fmt::format("channel_tolerance {} is outside [0, 255] levels", channel_tolerance);
  if (!(max_fraction_differing >= 0 && max_fraction_differing <= 1))
    return fmt::format("max_fraction_differing {} is outside [0, 1]", max_fraction_differing);
  return {};
}

bool golden_update_requested() {
  const char* v = std::getenv("IVORYBILL_UPDATE_GOLDEN");
  return v && std::string(v) == "1";
}

namespace {

constexpr const char* kHowToUpdate =
    "If the change is intended, regenerate with IVORYBILL_UPDATE_GOLDEN=1 (tests/qa/golden/README.md), "
    "look at the new baseline and commit it.";

fs::path output_dir(const fs::path& rendered, const GoldenOptions& o) {
  fs::path dir = o.failure_dir.empty() ? rendered.parent_path() : o.failure_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IOError(fmt::format("cannot create {}: {}", dir.string(), ec.message()));
  return dir;
}

// Copies the rendered picture out of a scratch folder that may be removed when the test ends.
fs::path keep_rendered(const fs::path& rendered, const fs::path& baseline, const GoldenOptions& o) {
  const fs::path copy = output_dir(rendered, o) / (baseline.stem().string() + ".rendered.png");
  if (fs::absolute(copy) == fs::absolute(rendered)) return copy;
  std::error_code ec;
  fs::copy_file(rendered, copy, fs::copy_options::overwrite_existing, ec);
  if (ec) throw IOError(fmt::format("cannot copy {} to {}: {}", rendered.string(), copy.string(), ec.message()));
  return copy;
}

}  // namespace

GoldenComparison compare_with_golden(const fs::path& rendered, const fs::path& baseline,
                                     const GoldenOptions& options) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("golden comparison: " + why);
  GoldenComparison out;
  const RgbImage now = read_png(rendered);

  if (options.update) {
    std::error_code ec;
    fs::create_directories(baseline.parent_path(), ec);
    write_png(now, baseline);
    out.outcome = GoldenOutcome::baseline_written;
    out.message = fmt::format("baseline {} written ({}x{}) from {}", baseline.string(), now.width, now.height,
                              rendered.string());
    return out;
  }

  if (!fs::exists(baseline)) {
    out.outcome = GoldenOutcome::missing_baseline;
    out.rendered_copy = keep_rendered(rendered, baseline, options);
    out.message = fmt::format(
        "baseline {} does not exist. Create it by running the test with IVORYBILL_UPDATE_GOLDEN=1, look at it "
        "and commit it (tests/qa/golden/README.md). Rendered picture: {}",
        baseline.string(), out.rendered_copy.string());
    return out;
  }

  const RgbImage golden = read_png(baseline);
  if (golden.width != now.width || golden.height != now.height) {
    out.outcome = GoldenOutcome::size_mismatch;
    out.rendered_copy = keep_rendered(rendered, baseline, options);
    out.message = fmt::format("rendered {}x{} but baseline {} is {}x{}. Rendered picture: {}. {}", now.width,
                              now.height, baseline.string(), golden.width, golden.height,
                              out.rendered_copy.string(), kHowToUpdate);
    return out;
  }

  out.difference = compare_images(golden, now, options.channel_tolerance);
  if (out.difference.fraction_differing <= options.max_fraction_differing) {
    out.outcome = GoldenOutcome::matched;
    out.message = fmt::format("{} matched: {:.4f} % of pixels differ by more than {} levels (limit {:.4f} %), "
                              "largest difference {} levels",
                              baseline.filename().string(), 100 * out.difference.fraction_differing,
                              options.channel_tolerance, 100 * options.max_fraction_differing,
                              out.difference.max_abs);
    return out;
  }

  out.outcome = GoldenOutcome::differs;
  out.rendered_copy = keep_rendered(rendered, baseline, options);
  out.difference_png = output_dir(rendered, options) / (baseline.stem().string() + ".difference.png");
  write_png(difference_image(golden, now, options.channel_tolerance), out.difference_png);
  out.message = fmt::format(
      "rendered picture differs from baseline {}: {:.4f} % of pixels differ by more than {} levels (limit "
      "{:.4f} %); mean difference {:.3f}, largest {} levels. Rendered: {}  Difference (yellow scale, black = "
      "within tolerance): {}. {}",
      baseline.string(), 100 * out.difference.fraction_differing, options.channel_tolerance,
      100 * options.max_fraction_differing, out.difference.mean_abs, out.difference.max_abs,
      out.rendered_copy.string(), out.difference_png.string(), kHowToUpdate);
  return out;
}

}  // namespace ivorybill::qa
