// The wingbeat stage on the phantom's true rig (data_samples/phantom_sample/tucked/truth_rig.json) and the
// starling curves: its files read back by their own readers (motion.json, BVH, .pvd, .trc, CSV), the paths it
// writes fitted back as a marker file, the girdle and the chord against the published numbers, and bad inputs
// named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/pvd_collection.h"
#include "motion/bvh_export.h"
#include "motion/motion_cycle.h"
#include "motion/trc_file.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

class WingbeatStage : public ::testing::Test {
 protected:
  void SetUp() override {
    // The load stage needs a volume; the wingbeat reads none of it (a rig_file is given).
    std::string bytes(4 * 4 * 4 * 2, '\0');
    for (std::size_t i = 0; i < bytes.size(); i += 2) {
      const std::int16_t air = -1000;
      std::memcpy(&bytes[i], &air, 2);
    }
    write_file_atomic(dir_ / "air.raw", bytes);
    write_file_atomic(dir_ / "air.raw.json", R"({"dims": [4, 4, 4], "spacing": [1, 1, 1], "scalar_type": "int16"})");
    const std::filesystem::path src = ivorybill::testing::source_dir();
    write_file_atomic(
        dir_ / "p.yaml",
        fmt::format("pipeline: wingbeat_test\ninput: air.raw\nstages:\n  load:\n    calibrate: none\n"
                    "  wingbeat:\n    rig_file: {}\n    curves: {}\n    frames: 60\n    pictures: false\n",
                    (src / "data_samples/phantom_sample/tucked/truth_rig.json").string(),
                    (src / "data_samples/kinematics/dial1991_starling.yaml").string()));
  }
  RunOutcome run(const std::vector<std::string>& sets = {}, const std::string& out = "run") {
    ConfigOverrides o;
    o.sets = sets;
    RunOptions r;
    r.out = dir_ / out;
    r.force = true;
    r.command_line = "test";
    return run_pipeline(load_pipeline(dir_ / "p.yaml", o), r);
  }
  std::string error_of(const std::vector<std::string>& sets) {
    try {
      run(sets, "bad");
    } catch (const std::exception& e) {
      return e.what();
    }
    return "no error";
  }
  static nlohmann::json wingbeat_metrics(const RunOutcome& r) {
    return nlohmann::json::parse(read_file(r.run_dir / "metrics.json"))["wingbeat"];
  }
  ivorybill::testing::ScratchDir dir_;
};

TEST_F(WingbeatStage, FitsTheCurvesPathsAndWritesFilesTheirReadersAccept) {
  const RunOutcome r = run();
  const nlohmann::json m = wingbeat_metrics(r);
  for (const char* wing : {"l_wing", "r_wing"}) {
    const nlohmann::json& w = m["wings"][wing];
    EXPECT_TRUE(w["markers_from_curves"].get<bool>());
    EXPECT_LE(w["marker_rms_mm"].get<double>(), 0.1) << wing;  // noise-free paths, 0.5 mm marker sd
    // The thesis's ~30 % change of the shoulder-wrist chord between the flexed and the extended wing.
    EXPECT_NEAR(w["chord_change_percent"].get<double>(), 30.0, 10.0) << wing;
    for (const auto& [dof, d] : w["dofs"].items()) {
      EXPECT_GE(d["limit_margin_deg"].get<double>(), 0.0) << dof;
      EXPECT_LE(d["closure_deg"].get<double>(), 0.1) << dof;
    }
    EXPECT_LT(w["per_frame_baseline"]["jitter_ratio_whole_over_baseline"].get<double>(), 1.0);
  }
  // The girdle: the shoulder gap spans the starling's furcula range (11.5 -> 19 mm) scaled by the rest gap.
  const double rest = m["girdle"]["model_rest_gap_mm"], lo = m["girdle"]["shoulder_gap_min_mm"],
               hi = m["girdle"]["shoulder_gap_max_mm"];
  EXPECT_NEAR(lo, rest, 0.05 * rest);
  EXPECT_NEAR(hi, rest * 19.0 / 11.5, 0.05 * rest * 19.0 / 11.5);

  const std::filesystem::path out = r.run_dir / "wingbeat";
  const motion::MotionCycle cycle = motion::motion_from_json(nlohmann::json::parse(read_file(out / "motion.json")));
  EXPECT_EQ(cycle.frame_count(), 60u);
  EXPECT_GE(cycle.index("l_patagium_0"), 0);
  const motion::BvhDocument bvh = motion::parse_bvh(read_file(out / "skeleton.bvh"), "skeleton.bvh");
  EXPECT_EQ(bvh.joints.size(), cycle.joints.size());
  EXPECT_EQ(bvh.frames.size(), 60u);
  EXPECT_NEAR(bvh.frame_time_s, cycle.period_s / 60.0, 1e-12);
  EXPECT_EQ(io::read_pvd(out / "skeleton.pvd").size(), 60u);
  const motion::TrcRecord paths = motion::read_trc(out / "paths.trc");
  EXPECT_EQ(paths.markers.frame_count(), 60u);
  EXPECT_GE(paths.markers.find("l_wingtip"), 0);
  std::istringstream angles(read_file(out / "joint_angles.csv"));
  std::string header, line;
  std::getline(angles, header);
  EXPECT_THAT(header, HasSubstr("l_shoulder.y_deg,l_shoulder.y_sd_deg,l_shoulder.y_markers_only_sd_deg"));
  int rows = 0;
  while (std::getline(angles, line)) ++rows;
  EXPECT_EQ(rows, 60);
}

TEST_F(WingbeatStage, ItsOwnPathsReadBackAsMarkersFitTheSameMotion) {
  const RunOutcome first = run();
  const std::filesystem::path trc = first.run_dir / "wingbeat/paths.trc";
  const RunOutcome again = run({"wingbeat.markers=" + trc.string(), "wingbeat.cycles=one",
                                "wingbeat.scale_markers=false", "wingbeat.girdle=false"},
                               "again");
  const nlohmann::json m = wingbeat_metrics(again);
  // The paths were made with the girdle's spread: fitted without it, the shoulder offset shows as residual.
  // With the girdle on both runs agree to the fit's accuracy.
  const RunOutcome same =
      run({"wingbeat.markers=" + trc.string(), "wingbeat.cycles=one", "wingbeat.scale_markers=false"}, "same");
  const nlohmann::json s = wingbeat_metrics(same);
  EXPECT_FALSE(s["wings"]["l_wing"]["markers_from_curves"].get<bool>());
  EXPECT_LE(s["wings"]["l_wing"]["marker_rms_mm"].get<double>(), 0.1);
  EXPECT_GT(m["wings"]["l_wing"]["marker_rms_mm"].get<double>(), s["wings"]["l_wing"]["marker_rms_mm"].get<double>());
  EXPECT_NEAR(s["period_s"].get<double>(), wingbeat_metrics(first)["period_s"].get<double>(), 1e-9);
}

// The bundled paths (data_samples/kinematics/dial1991_sample_paths.trc, made by this stage on the true rig)
// fit back as its README says.
TEST_F(WingbeatStage, TheBundledPathsFitBack) {
  const std::string trc =
      (ivorybill::testing::source_dir() / "data_samples/kinematics/dial1991_sample_paths.trc").string();
  const nlohmann::json m = wingbeat_metrics(
      run({"wingbeat.markers=" + trc, "wingbeat.cycles=one", "wingbeat.scale_markers=false", "wingbeat.frames=120"},
          "bundled"));
  EXPECT_NEAR(m["period_s"].get<double>(), 0.125, 1e-9);
  for (const char* wing : {"l_wing", "r_wing"}) EXPECT_LE(m["wings"][wing]["marker_rms_mm"].get<double>(), 0.1);
}

// A lab record of three and a half wingbeats of a bird flying forward and turning, with a dorsal marker and a
// missing stretch: turned into the body frame, cut into cycles and averaged, it gives the motion back.
TEST_F(WingbeatStage, ALabRecordOfSeveralBeatsIsCutAveragedAndFitted) {
  // The body frame is rebuilt from the shoulder markers, so the girdle's coracoids slide: a swing would drop the
  // shoulders' midpoint, and the frame with it (docs/marker_data.md).
  const RunOutcome first = run({"wingbeat.girdle_coracoid=slide"});
  const motion::TrcRecord one = motion::read_trc(first.run_dir / "wingbeat/paths.trc");
  const motion::MarkerSeries& body = one.markers;  // one cycle, body coordinates
  const std::size_t n = body.frame_count();
  const double period = wingbeat_metrics(first)["period_s"].get<double>();
  motion::MarkerSeries lab;
  lab.names = body.names;
  lab.names.push_back("dorsal");
  lab.source = "test";
  const std::size_t total = n * 7 / 2;
  for (std::size_t k = 0; k < total; ++k) {
    const double t = period * static_cast<double>(k) / static_cast<double>(n);
    // The body flies along +x at 5 m/s, yawing slowly; body (a, l, d) -> lab rotation about the lab's z.
    const double yaw = 0.4 * t / period;
    const glm::dvec3 origin(5000.0 * t, 20.0 * std::sin(t / period), 100.0);
    const glm::dvec3 a(std::cos(yaw), std::sin(yaw), 0.0), l(-std::sin(yaw), std::cos(yaw), 0.0), d(0.0, 0.0, 1.0);
    std::vector<glm::dvec3> row;
    for (std::size_t m = 0; m < body.marker_count(); ++m) {
      const glm::dvec3 b = body.positions[k % n][m];
      row.push_back(origin + b.x * a + b.y * l + b.z * d);
    }
    row.push_back(origin + 25.0 * d);  // on the back, above the shoulders' midpoint (docs/marker_data.md)
    if (k >= 50 && k < 56) row[2] = glm::dvec3(std::numeric_limits<double>::quiet_NaN());  // l_wrist unseen
    lab.time_s.push_back(t);
    lab.positions.push_back(std::move(row));
  }
  write_file_atomic(dir_ / "lab.trc", motion::write_trc_text(lab, static_cast<double>(n) / period, "lab.trc"));
  const RunOutcome r = run({"wingbeat.markers=" + (dir_ / "lab.trc").string(), "wingbeat.marker_frame=lab",
                            "wingbeat.cycles=average", "wingbeat.scale_markers=true", "wingbeat.girdle_coracoid=slide"},
                           "lab");
  const nlohmann::json m = wingbeat_metrics(r);
  EXPECT_EQ(m["marker_file"]["cycles"].get<int>(), 3);
  EXPECT_NEAR(m["marker_file"]["period_s"].get<double>(), period, 0.005 * period);
  EXPECT_NEAR(m["marker_file"]["scale"]["factor"].get<double>(), 1.0, 0.01);
  for (const char* wing : {"l_wing", "r_wing"}) {
    EXPECT_FALSE(m["wings"][wing]["markers_from_curves"].get<bool>());
    EXPECT_LE(m["wings"][wing]["marker_rms_mm"].get<double>(), 0.2) << wing;
  }
}

TEST_F(WingbeatStage, BadInputsAreNamed) {
  // A rig without a joint the motion needs.
  auto rig = nlohmann::json::parse(
      read_file(ivorybill::testing::source_dir() / "data_samples/phantom_sample/tucked/truth_rig.json"));
  // Cut the wing after the wrist: drop the carpometacarpus and everything below it.
  std::set<std::string> cut = {"l_carpometacarpus"};
  nlohmann::json kept = nlohmann::json::array();
  for (const auto& j : rig["joints"]) {
    if (cut.count(j["name"].get<std::string>()) ||
        (j["parent"].is_string() && cut.count(j["parent"].get<std::string>()))) {
      cut.insert(j["name"].get<std::string>());
      continue;
    }
    kept.push_back(j);
  }
  rig["joints"] = kept;
  write_file_atomic(dir_ / "short_rig.json", rig.dump());
  EXPECT_THAT(error_of({"wingbeat.rig_file=" + (dir_ / "short_rig.json").string()}), HasSubstr("'l_carpometacarpus'"));
  // A malformed rig.json names the file.
  write_file_atomic(dir_ / "broken.json", "{\"schema\": \"ivorybill.rig/1\", \"joints\": 3}");
  const std::string broken = error_of({"wingbeat.rig_file=" + (dir_ / "broken.json").string()});
  EXPECT_THAT(broken, HasSubstr("broken.json"));
  write_file_atomic(dir_ / "other.json", "{\"schema\": \"ivorybill.rig/2\"}");
  EXPECT_THAT(error_of({"wingbeat.rig_file=" + (dir_ / "other.json").string()}), HasSubstr("ivorybill.rig/2"));
  // Marker names not in the file: the file's names and the nearest are given.
  const RunOutcome first = run();
  const std::string trc = (first.run_dir / "wingbeat/paths.trc").string();
  const std::string missing =
      error_of({"wingbeat.markers=" + trc, "wingbeat.cycles=one", "wingbeat.marker_names={l_wrist: L_WRST}"});
  EXPECT_THAT(missing, HasSubstr("L_WRST"));
  EXPECT_THAT(missing, HasSubstr("l_wrist"));
  // A marker missing in every frame.
  motion::TrcRecord rec = motion::read_trc(trc);
  const int tip = rec.markers.find("l_wingtip");
  ASSERT_GE(tip, 0);
  for (auto& row : rec.markers.positions) row[static_cast<std::size_t>(tip)] = glm::dvec3(std::nan(""));
  write_file_atomic(dir_ / "no_tip.trc", motion::write_trc_text(rec.markers, rec.data_rate_hz, "no_tip.trc"));
  const std::string no_tip = error_of({"wingbeat.markers=" + (dir_ / "no_tip.trc").string(), "wingbeat.cycles=one"});
  EXPECT_THAT(no_tip, HasSubstr("l_wingtip"));
  EXPECT_THAT(no_tip, HasSubstr("missing in every"));
  // Curves the rig cannot follow: protraction beyond the rig's 55 deg.
  std::string curves = read_file(ivorybill::testing::source_dir() / "data_samples/kinematics/dial1991_starling.yaml");
  const std::size_t at = curves.find("humeral_protraction");
  ASSERT_NE(at, std::string::npos);
  const std::size_t value = curves.find("value_deg: 55", at);
  ASSERT_NE(value, std::string::npos);
  curves.replace(value, std::string("value_deg: 55").size(), "value_deg: 75");
  write_file_atomic(dir_ / "wide.yaml", curves);
  const std::string wide = error_of({"wingbeat.curves=" + (dir_ / "wide.yaml").string()});
  EXPECT_THAT(wide, HasSubstr("outside the rig's limits"));
  EXPECT_THAT(wide, HasSubstr("shoulder.z"));
  // An unknown role in marker_names is refused before any work, with the nearest role.
  EXPECT_THAT(error_of({"wingbeat.marker_names={l_wirst: X}"}), HasSubstr("did you mean 'l_wrist'"));
}

}  // namespace
}  // namespace ivorybill::pipeline
