// ivorybill phantom --preset tiny|sample|thesis [--pose tucked|spread] [--feathers] [--metal] --out DIR
// Writes ct.nrrd (HU), labels_tissue.nrrd, labels_bones.nrrd and truth.json (last, so a folder with a
// truth file is complete).
#include <chrono>
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/progress_display.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/memory.h"
#include "io/nrrd_writer.h"
#include "phantom/phantom.h"

namespace ivorybill::cli {
namespace {

struct PhantomFlags {
  std::string preset = "sample";
  std::string pose = "tucked";
  bool feathers = false;
  bool metal = false;
  std::uint64_t seed = 1;
  bool raw = false;
  std::string out;
};

}  // namespace

Command add_phantom_command(CLI::App& app) {
  auto f = std::make_shared<PhantomFlags>();
  CLI::App* sub = app.add_subcommand(
      "phantom", "write a synthetic woodpecker CT scan with its ground truth (ct.nrrd, label maps, truth.json)");
  sub->add_option("--preset", f->preset,
                  "tiny (tests), sample (256x256x160), medium (512x512x258) or thesis (1024x1024x515)")
      ->capture_default_str();
  sub->add_option("--pose", f->pose, "tucked or spread (wings partly spread)")->capture_default_str();
  sub->add_flag("--feathers", f->feathers, "add remiges and rectrices as thin sheets of skin-like density");
  sub->add_flag("--metal", f->metal, "add a lead pellet with streaks in the left wing");
  sub->add_option("--seed", f->seed, "noise seed (same seed, same volume)")->capture_default_str();
  sub->add_flag("--raw", f->raw, "write uncompressed NRRD (much faster for the thesis preset)");
  sub->add_option("--out", f->out, "output folder")->required();

  return [f]() -> int {
    phantom::PhantomOptions o;
    o.preset = phantom::parse_preset(f->preset);
    o.pose = phantom::parse_pose(f->pose);
    o.feathers = f->feathers;
    o.metal = f->metal;
    o.seed = f->seed;
    if (std::string why = o.validate(); !why.empty()) throw ConfigError("phantom: " + why);

    std::filesystem::path out(f->out);
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) throw IOError(fmt::format("cannot create {}: {}", out.string(), ec.message()));
    // A folder whose truth.json is missing is not a finished phantom; remove it first.
    std::filesystem::remove(out / "truth.json", ec);

    const auto t0 = std::chrono::steady_clock::now();
    phantom::Phantom p;
    {
      ProgressDisplay display;
      p = phantom::make_phantom(o, display.callback());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    io::NrrdWriteOptions w;
    w.gzip = !f->raw;
    w.key_values = {{"ivorybill_phantom", fmt::format("preset={} pose={} feathers={} metal={} seed={}", f->preset, f->pose,
                                                      o.feathers, o.metal, o.seed)}};
    w.content = "ivorybill phantom CT (HU)";
    io::write_nrrd(out / "ct.nrrd", p.ct, w);
    w.content = "tissue labels: 0 air, 1 soft tissue, 2 bone, 3 feather, 4 metal, 5 patagium";
    io::write_nrrd(out / "labels_tissue.nrrd", p.tissue, w);
    w.content = "bone ids (see truth.json bones)";
    io::write_nrrd(out / "labels_bones.nrrd", p.bones, w);
    write_file_atomic(out / "truth.json", p.truth.dump(2) + "\n");

    const auto& g = p.ct.geometry;
    std::printf("phantom %s, %s: %lld x %lld x %lld voxels at %.3g x %.3g x %.3g mm, made in %.2f s\nwritten to %s\n",
                f->preset.c_str(), f->pose.c_str(), static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]),
                static_cast<long long>(g.dims[2]), g.spacing.x, g.spacing.y, g.spacing.z, seconds, out.string().c_str());
    return 0;
  };
}

}  // namespace ivorybill::cli
