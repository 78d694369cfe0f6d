#include "pipeline/sweep_config.h"

#include <chrono>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::ivorybill::testing::write_text;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;

// A base pipeline (the reconstruction stages) next to an empty input file: validation only checks that
// inputs exist. The sweep file lives in sweeps/, so relative paths are visibly relative to it.
class SweepConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    write_text(dir_ / "data/a/ct.nrrd", "");
    write_text(dir_ / "data/b/ct.nrrd", "");
    write_text(dir_ / "data/b/notes.txt", "");
    write_text(dir_ / "pipelines/base.yaml",
               "pipeline: base\n"
               "input: ../data/a/ct.nrrd\n"
               "stages:\n"
               "  load: {}\n"
               "  hu_statistics: {}\n"
               "  thresholds: {}\n"
               "  skin_mask: {}\n"
               "  bone_mask: {}\n"
               "  skin_surface: {}\n"
               "  skeleton_surface: {}\n"
               "  qa_images: {}\n");
  }
  std::filesystem::path write(const std::string& body, const std::string& name = "sweep.yaml") {
    auto p = dir_ / "sweeps" / name;
    write_text(p, "sweep: test\npipeline: ../pipelines/base.yaml\n" + body);
    return p;
  }
  std::string error_of(const std::string& body, bool force = false) {
    try {
      load_sweep(write(body), force);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
  ivorybill::testing::ScratchDir dir_;
};

std::vector<std::string> values_of(const SweepRun& r) {
  std::vector<std::string> v;
  for (const auto& [p, x] : r.parameters) v.push_back(x);
  return v;
}

TEST_F(SweepConfigTest, GridIsTheProductInFileOrderLastAxisFastest) {
  SweepConfig s =
      load_sweep(write("grid:\n"
                       "  thresholds.air_tissue_hu: [-500, -400]\n"
                       "  skin_surface.smoothing_iterations: {from: 0, to: 30, step: 10}\n"));
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.pipeline, (dir_.path() / "pipelines/base.yaml").lexically_normal());
  EXPECT_THAT(s.parameter_paths, ElementsAre("thresholds.air_tissue_hu", "skin_surface.smoothing_iterations"));
  ASSERT_EQ(s.runs.size(), 8u);
  EXPECT_THAT(values_of(s.runs[0]), ElementsAre("-500", "0"));
  EXPECT_THAT(values_of(s.runs[1]), ElementsAre("-500", "10"));
  EXPECT_THAT(values_of(s.runs[3]), ElementsAre("-500", "30"));
  EXPECT_THAT(values_of(s.runs[4]), ElementsAre("-400", "0"));
  EXPECT_THAT(values_of(s.runs[7]), ElementsAre("-400", "30"));
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    EXPECT_EQ(s.runs[i].index, i);
    EXPECT_EQ(s.runs[i].id, sweep_run_id(i, 8));
    // no inputs given: the base pipeline's
    EXPECT_EQ(s.runs[i].input, (dir_.path() / "data/a/ct.nrrd").lexically_normal());
  }
  EXPECT_EQ(s.runs[5].id, "run-0005");
}

// As for pipeline files (found by fuzzing): the sweep's strings go into sweep.json and its hash.
TEST_F(SweepConfigTest, TextThatIsNotUtf8IsAConfigError) {
  EXPECT_THAT(error_of("description: \xfe\n"), HasSubstr("sweep.yaml:3: byte 0xFE at column 14 is not UTF-8 text"));
}

// Found by fuzzing: a name longer than the file system takes (ENAMETOOLONG) escaped as std::filesystem_error from
// the check that the base pipeline exists; it is a ConfigError like any missing file.
TEST_F(SweepConfigTest, APathTheFileSystemRefusesIsAConfigError) {
  const std::string long_name(300, 'p');
  const auto file = dir_ / "sweeps" / "long.yaml";
  write_text(file, "sweep: test\npipeline: " + long_name + ".yaml\n");
  try {
    load_sweep(file);
    ADD_FAILURE() << "a base pipeline with a 305-character name was found";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(long_name));
  }
  write_text(file, "sweep: test\npipeline: ../pipelines/base.yaml\ninputs: [" + long_name + "/ct.nrrd]\n");
  EXPECT_THROW(load_sweep(file), ConfigError);
}

TEST_F(SweepConfigTest, RunIdsArePaddedToFourDigitsOrMore) {
  EXPECT_EQ(sweep_run_id(0, 1), "run-0000");
  EXPECT_EQ(sweep_run_id(42, 10000), "run-0042");
  EXPECT_EQ(sweep_run_id(42, 10001), "run-00042");
  EXPECT_EQ(sweep_run_id(123456, 200000), "run-123456");
}

TEST_F(SweepConfigTest, ZipVariesTogetherInsideTheGrid) {
  SweepConfig s =
      load_sweep(write("grid:\n"
                       "  skin_surface.smoothing_iterations: [10, 20]\n"
                       "zip:\n"
                       "  skin_surface.decimate_reduction: [0.3, 0.5, 0.7]\n"
                       "  skeleton_surface.decimate_reduction: [0.2, 0.4, 0.6]\n"));
  EXPECT_THAT(s.zip_paths, ElementsAre("skin_surface.decimate_reduction", "skeleton_surface.decimate_reduction"));
  ASSERT_EQ(s.runs.size(), 6u);
  EXPECT_THAT(values_of(s.runs[0]), ElementsAre("10", "0.3", "0.2"));
  EXPECT_THAT(values_of(s.runs[2]), ElementsAre("10", "0.7", "0.6"));
  EXPECT_THAT(values_of(s.runs[3]), ElementsAre("20", "0.3", "0.2"));
}

TEST_F(SweepConfigTest, InputsAreGlobbedRelativeToTheSweepFileAndOutermost) {
  SweepConfig s =
      load_sweep(write("inputs: [../data/*/ct.nrrd, ../data/a/ct.nrrd]\n"
                       "grid:\n"
                       "  skin_surface.smoothing_iterations: [10, 20]\n"));
  // the second entry names a scan the glob already gave: it is not run twice
  ASSERT_EQ(s.inputs.size(), 2u);
  EXPECT_EQ(s.inputs[0], (dir_.path() / "data/a/ct.nrrd").lexically_normal());
  EXPECT_EQ(s.inputs[1], (dir_.path() / "data/b/ct.nrrd").lexically_normal());
  ASSERT_EQ(s.runs.size(), 4u);
  EXPECT_EQ(s.runs[1].input, s.inputs[0]);
  EXPECT_EQ(s.runs[2].input, s.inputs[1]);
  EXPECT_THAT(values_of(s.runs[2]), ElementsAre("10"));
  // a glob in a folder component, matching one file
  SweepConfig t = load_sweep(write("inputs: ['../data/?/n*.txt']\n"));
  ASSERT_EQ(t.runs.size(), 1u);
  EXPECT_EQ(t.runs[0].input, (dir_.path() / "data/b/notes.txt").lexically_normal());
}

TEST_F(SweepConfigTest, AGlobMatchingNothingOrAMissingInputIsAnError) {
  std::string e = error_of("inputs:\n  - ../data/*/missing.nrrd\n  - ../data/c/ct.nrrd\n");
  EXPECT_THAT(e, HasSubstr("sweep.yaml:4: inputs[0]: '../data/*/missing.nrrd' matches nothing"));
  EXPECT_THAT(e, HasSubstr("inputs[1]: '../data/c/ct.nrrd' does not exist"));
}

TEST_F(SweepConfigTest, RunOverridesLoadThePipelineWithFixedSetsAndParameters) {
  SweepConfig s =
      load_sweep(write("inputs: [../data/b/ct.nrrd]\n"
                       "set: {qa_images.all_views: false}\n"
                       "grid:\n"
                       "  thresholds.air_tissue_hu: [~, -450.5]\n"
                       "  surface.method: [flying_edges, openvdb]\n"));
  ASSERT_EQ(s.runs.size(), 4u);
  EXPECT_THAT(s.fixed_sets, ElementsAre("qa_images.all_views=false"));
  ConfigOverrides o = s.runs[3].overrides(s);
  EXPECT_EQ(*o.input, (dir_.path() / "data/b/ct.nrrd").lexically_normal());
  EXPECT_THAT(o.sets,
              ElementsAre("qa_images.all_views=false", "thresholds.air_tissue_hu=-450.5", "surface.method=openvdb"));

  auto option = [](const PipelineConfig& c, const std::string& stage) -> const ResolvedOptions& {
    for (const auto& st : c.stages)
      if (st.definition->name == stage) return st.options;
    throw std::runtime_error("no stage " + stage);
  };
  PipelineConfig c3 = load_run_config(s, s.runs[3]);
  EXPECT_EQ(c3.input, (dir_.path() / "data/b/ct.nrrd").lexically_normal());
  EXPECT_FALSE(option(c3, "qa_images").boolean("all_views"));
  EXPECT_DOUBLE_EQ(option(c3, "thresholds").number("air_tissue_hu"), -450.5);
  // the family rule: "surface" sets both surfaces
  EXPECT_EQ(option(c3, "skin_surface").text("method"), "openvdb");
  EXPECT_EQ(option(c3, "skeleton_surface").text("method"), "openvdb");
  PipelineConfig c0 = load_run_config(s, s.runs[0]);
  EXPECT_FALSE(option(c0, "thresholds").has("air_tissue_hu"));  // ~: the suggestion
  EXPECT_EQ(option(c0, "skin_surface").text("method"), "flying_edges");
  EXPECT_NE(c0.hash(), c3.hash());
}

TEST_F(SweepConfigTest, RangesByCountHaveNoRoundingNoise) {
  SweepConfig s =
      load_sweep(write("grid:\n"
                       "  skin_surface.decimate_reduction: {from: 0.1, to: 0.5, count: 5}\n"
                       "  thresholds.window_level_hu: {from: 0, to: 100, count: 3}\n"
                       "  thresholds.window_width_hu: {from: 100, to: 100.3, step: 0.1}\n"));
  std::vector<std::string> dec, level, width;
  for (const auto& r : s.runs) {
    if (r.index % 12 == 0) dec.push_back(r.parameters[0].second);
    if (r.index < 12 && r.index % 4 == 0) level.push_back(r.parameters[1].second);
    if (r.index < 4) width.push_back(r.parameters[2].second);
  }
  EXPECT_EQ(s.runs.size(), 5u * 3u * 4u);
  EXPECT_THAT(dec, ElementsAre("0.1", "0.2", "0.3", "0.4", "0.5"));
  EXPECT_THAT(level, ElementsAre("0", "50", "100"));
  EXPECT_THAT(width, ElementsAre("100", "100.1", "100.2", "100.3"));
}

TEST_F(SweepConfigTest, UnknownPathsNameFileLineAndTheNearestValidPath) {
  std::string e = error_of(
      "grid:\n"
      "  skin_surface.smoothing_iteration: [1, 2]\n"
      "  skin_surfce.method: [openvdb]\n"
      "  nostage.key: [1]\n"
      "  smoothing_iterations: [1]\n");
  EXPECT_THAT(e, HasSubstr("4 problems in the sweep file"));
  EXPECT_THAT(e, HasSubstr("sweep.yaml:4: grid.skin_surface.smoothing_iteration: stage skin_surface has no option "
                           "'smoothing_iteration' (did you mean skin_surface.smoothing_iterations?)"));
  EXPECT_THAT(e, HasSubstr("sweep.yaml:5: grid.skin_surfce.method: unknown stage 'skin_surfce'"));
  EXPECT_THAT(e, HasSubstr("(did you mean skin_surface.method?)"));
  EXPECT_THAT(e, HasSubstr("sweep.yaml:6: grid.nostage.key: unknown stage 'nostage'"));
  EXPECT_THAT(e, HasSubstr("grid.smoothing_iterations: 'smoothing_iterations' is not an option path"));
}

TEST_F(SweepConfigTest, ValuesAreCheckedAgainstTheOptionSchemaAtLoad) {
  std::string e = error_of(
      "set:\n"
      "  qa_images.all_views: no\n"
      "grid:\n"
      "  thresholds.air_tissue_hu: [-500, -5000]\n"
      "  skin_surface.smoothing_iterations: {from: 0, to: 1, step: 0.5}\n"
      "  surface.method: [flying_edges, openvbd]\n");
  EXPECT_THAT(e, HasSubstr("sweep.yaml:4: set.qa_images.all_views: got 'no'; expected true or false"));
  EXPECT_THAT(
      e,
      HasSubstr(
          "sweep.yaml:6: grid.thresholds.air_tissue_hu[1]: got '-5000'; expected a number between -1024 and 3071 HU"));
  EXPECT_THAT(e,
              HasSubstr("sweep.yaml:7: grid.skin_surface.smoothing_iterations[1]: got '0.5'; expected a whole number"));
  EXPECT_THAT(e, HasSubstr("sweep.yaml:8: grid.surface.method[1]: got 'openvbd'; expected one of"));
  EXPECT_THAT(e, HasSubstr("did you mean openvdb? (for skin_surface)"));
}

TEST_F(SweepConfigTest, BadAxesAreClearErrors) {
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: []\n"), HasSubstr("empty axis"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: 10\n"),
              HasSubstr("a single value belongs in set:"));
  EXPECT_THAT(error_of("grid: {}\n"), HasSubstr("grid: no axes"));
  EXPECT_THAT(
      error_of("zip:\n  skin_surface.decimate_reduction: [0.3, 0.5]\n  skeleton_surface.decimate_reduction: [0.3]\n"),
      HasSubstr("zip.skeleton_surface.decimate_reduction: has 1 values but zip.skin_surface.decimate_reduction has 2"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: {from: 0, to: 30, step: 0}\n"),
              HasSubstr("step must be > 0, got 0"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: {from: 30, to: 0, step: 10}\n"),
              HasSubstr("from (30) is greater than to (0)"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: {from: 0, to: 30}\n"),
              HasSubstr("either step or count"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: {from: 0, to: 30, stpe: 10}\n"),
              HasSubstr("unknown range key 'stpe' (did you mean step?)"));
  EXPECT_THAT(error_of("grid:\n  skin_surface.smoothing_iterations: [10, 20, 10]\n"),
              HasSubstr("value 10 is given twice"));
}

TEST_F(SweepConfigTest, APathGivenTwiceIsAnError) {
  // the same key twice in the YAML
  EXPECT_THAT(error_of("grid:\n  skin_surface.method: [openvdb]\n  skin_surface.method: [flying_edges]\n"),
              HasSubstr("sweep.yaml:5: grid.skin_surface.method: duplicate key (first given on line 4)"));
  // fixed and swept
  EXPECT_THAT(
      error_of("set: {skin_surface.method: openvdb}\ngrid:\n  skin_surface.method: [flying_edges]\n"),
      HasSubstr(
          "grid.skin_surface.method: sets skin_surface.method, which set.skin_surface.method (line 3) sets already"));
  // a family path overlapping a stage path
  EXPECT_THAT(
      error_of("grid:\n  surface.smoothing_iterations: [1, 2]\nzip:\n  skeleton_surface.smoothing_iterations: [3]\n"),
      HasSubstr(
          "sets skeleton_surface.smoothing_iterations, which grid.surface.smoothing_iterations (line 4) sets already"));
}

TEST_F(SweepConfigTest, MaxRunsIsCheckedByCountingBeforeExpanding) {
  const std::string grid =
      "grid:\n  skin_surface.smoothing_iterations: [1, 2, 3]\n  skin_surface.decimate_reduction: [0.1, 0.2, 0.3, "
      "0.4]\n";
  std::string e = error_of("max_runs: 10\n" + grid);
  EXPECT_THAT(
      e,
      HasSubstr(
          "sweep.yaml:3: max_runs: the sweep expands to 12 runs (1 input x 3 (skin_surface.smoothing_iterations) x 4 "
          "(skin_surface.decimate_reduction)), above max_runs 10"));
  EXPECT_THAT(e, HasSubstr("--force"));
  EXPECT_EQ(load_sweep(write("max_runs: 10\n" + grid), true).runs.size(), 12u);
  EXPECT_EQ(load_sweep(write("max_runs: 12\n" + grid)).runs.size(), 12u);
  // 10^12 runs: refused at once, nothing expanded
  const auto t0 = std::chrono::steady_clock::now();
  e = error_of(
      "grid:\n"
      "  thresholds.window_level_hu: {from: 0, to: 999, step: 1}\n"
      "  thresholds.window_width_hu: {from: 1, to: 1000, step: 1}\n"
      "  skin_surface.smoothing_iterations: {from: 0, to: 999, step: 1}\n"
      "  skin_surface.decimate_reduction: {from: 0, to: 0.999, count: 1000}\n");
  EXPECT_THAT(e, HasSubstr("the sweep expands to 1000000000000 runs"));
  EXPECT_THAT(e, HasSubstr("above max_runs 1000"));
  // A guard, not a benchmark: the count is refused in milliseconds, while expanding 10^12 runs would not end.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
}

TEST_F(SweepConfigTest, SettingsAreReadStrictly) {
  write_text(dir_ / "sweeps/reference/manifest.json", "{}");
  SweepConfig s =
      load_sweep(write("description: two smoothing settings\n"
                       "set: {qa_images.reference_run: reference}\n"
                       "results: {metrics: [surface_metrics.skin.area_mm2]}\n"
                       "slurm: {partition: short, time: '2-00:30:00', mem_mb: 4000, cpus: 4, throttle: 8}\n"
                       "cache: {dir: ../cache, max_gb: 1.5}\n"));
  EXPECT_EQ(s.description, "two smoothing settings");
  EXPECT_THAT(s.result_metrics, ElementsAre("surface_metrics.skin.area_mm2"));
  EXPECT_EQ(s.slurm.partition, "short");
  EXPECT_EQ(s.slurm.time, "2-00:30:00");
  EXPECT_EQ(s.slurm.mem_mb, 4000u);
  EXPECT_EQ(s.slurm.cpus, 4);
  EXPECT_EQ(s.slurm.throttle, 8);
  EXPECT_EQ(s.cache_dir, (dir_.path() / "cache").lexically_normal());
  EXPECT_EQ(s.cache_max_bytes, 1'500'000'000u);
  // an input path option is relative to the sweep file, passed on absolute
  ASSERT_EQ(s.fixed_sets.size(), 1u);
  EXPECT_THAT(s.fixed_sets[0], HasSubstr((dir_.path() / "sweeps/reference").lexically_normal().string()));
  PipelineConfig c = load_run_config(s, s.runs[0]);
  EXPECT_EQ(c.stages.back().options.text("reference_run"),
            (dir_.path() / "sweeps/reference").lexically_normal().string());

  SweepConfig d = load_sweep(write(""));
  EXPECT_EQ(d.slurm.time, "01:00:00");
  EXPECT_EQ(d.slurm.cpus, 2);
  EXPECT_EQ(d.max_runs, 1000u);
  EXPECT_TRUE(d.cache_dir.empty());
  EXPECT_EQ(d.cache_max_bytes, 20'000'000'000u);
  ASSERT_EQ(d.runs.size(), 1u);  // no axes: one run of the base pipeline
  EXPECT_TRUE(d.runs[0].parameters.empty());

  std::string e = error_of("slurm: {time: 'an hour', cpus: 0, mem: 4}\ncache: {max_gb: -1}\nmax_run: 5\n");
  EXPECT_THAT(e, HasSubstr("slurm.time: got 'an hour'; expected a Slurm time"));
  EXPECT_THAT(e, HasSubstr("slurm.cpus: got '0'; expected a whole number between 1 and 4096"));
  EXPECT_THAT(e, HasSubstr("slurm.mem: unknown key 'mem'"));
  EXPECT_THAT(e, HasSubstr("cache.max_gb: got '-1'"));
  EXPECT_THAT(e, HasSubstr("max_run: unknown key 'max_run' (did you mean max_runs?)"));
}

TEST_F(SweepConfigTest, MissingOrBrokenBasePipelineIsReported) {
  write_text(dir_ / "sweeps/nopipe.yaml", "sweep: x\n");
  try {
    load_sweep(dir_ / "sweeps/nopipe.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("pipeline: missing"));
  }
  write_text(dir_ / "pipelines/broken.yaml", "pipeline: broken\ninput: ../data/a/ct.nrrd\nstages:\n  lode: {}\n");
  write_text(dir_ / "sweeps/broken.yaml", "sweep: x\npipeline: ../pipelines/broken.yaml\n");
  try {
    load_sweep(dir_ / "sweeps/broken.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("broken.yaml:2: pipeline: the base pipeline does not load"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("unknown stage 'lode' (did you mean load?)"));
  }
}

TEST_F(SweepConfigTest, HashFollowsTheRunsNotTheSchedulingSettings) {
  const std::string grid = "grid:\n  skin_surface.smoothing_iterations: [10, 20]\n";
  SweepConfig a = load_sweep(write(grid));
  EXPECT_EQ(load_sweep(write(grid)).hash(), a.hash());
  EXPECT_EQ(load_sweep(write("slurm: {time: '02:00:00'}\nmax_runs: 5\ndescription: other\n" + grid)).hash(), a.hash());
  EXPECT_NE(load_sweep(write("grid:\n  skin_surface.smoothing_iterations: [10, 30]\n")).hash(), a.hash());
  EXPECT_NE(load_sweep(write("set: {qa_images.all_views: false}\n" + grid)).hash(), a.hash());
  // editing the base pipeline changes it too
  write_text(dir_ / "pipelines/base.yaml",
             "pipeline: base\ninput: ../data/a/ct.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n"
             "  thresholds: {}\n  skin_mask: {}\n  skin_surface: {}\n");
  EXPECT_NE(load_sweep(write(grid)).hash(), a.hash());

  nlohmann::json j = a.to_json();
  EXPECT_EQ(j["format"], "ivorybill-sweep/1");
  EXPECT_EQ(j["hash"], a.hash());
  EXPECT_EQ(j["run_count"], 2);
  EXPECT_EQ(j["runs"][1]["id"], "run-0001");
  EXPECT_EQ(j["runs"][1]["index"], 1);
  EXPECT_EQ(j["runs"][1]["parameters"]["skin_surface.smoothing_iterations"], "20");
  EXPECT_EQ(j["runs"][1]["input"], (dir_.path() / "data/a/ct.nrrd").lexically_normal().string());
}

TEST(SweepConfigExample, ThresholdsSweepIsSixteenRunsOnTheBundledSample) {
  SweepConfig s = load_sweep(ivorybill::testing::source_dir() / "configs/sweep_thresholds.yaml");
  EXPECT_EQ(s.name, "thresholds");
  ASSERT_EQ(s.runs.size(), 16u);
  EXPECT_THAT(s.parameter_paths, ElementsAre("thresholds.air_tissue_hu", "skin_surface.smoothing_iterations"));
  EXPECT_EQ(s.runs[0].input,
            (ivorybill::testing::source_dir() / "data_samples/phantom_sample/tucked/ct.nrrd").lexically_normal());
  std::set<std::string> thresholds, smoothing;
  for (const auto& r : s.runs) {
    thresholds.insert(r.parameters[0].second);
    smoothing.insert(r.parameters[1].second);
  }
  EXPECT_EQ(thresholds.size(), 4u);
  EXPECT_EQ(smoothing, (std::set<std::string>{"0", "10", "20", "30"}));
  EXPECT_THAT(s.fixed_sets, ::testing::Contains("qa_images.all_views=false"));
  EXPECT_EQ(load_run_config(s, s.runs[15]).name, "reconstruct");
}

}  // namespace
}  // namespace ivorybill::pipeline
