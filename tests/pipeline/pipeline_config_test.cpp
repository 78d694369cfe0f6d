#include "pipeline/pipeline_config.h"

#include <chrono>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

// A pipeline file next to an (empty) input file; validation only checks that the input exists.
class PipelineConfigTest : public ::testing::Test {
 protected:
  void SetUp() override { ivorybill::testing::write_text(dir_ / "scan.nrrd", ""); }
  std::filesystem::path write(const std::string& yaml) {
    auto p = dir_ / "p.yaml";
    ivorybill::testing::write_text(p, yaml);
    return p;
  }
  std::string error_of(const std::string& yaml, const ConfigOverrides& o = {}) {
    try {
      load_pipeline(write(yaml), o);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
  ivorybill::testing::ScratchDir dir_;
};

const char* kGood =
    "pipeline: reconstruct\n"
    "input: scan.nrrd\n"
    "stages:\n"
    "  load:\n"
    "    format: nrrd\n"
    "  hu_statistics:\n"
    "    bin_width_hu: 5\n";

TEST_F(PipelineConfigTest, ReadsStagesInOrderWithDefaultsFilledIn) {
  PipelineConfig c = load_pipeline(write(kGood));
  EXPECT_EQ(c.name, "reconstruct");
  EXPECT_EQ(c.input, (dir_.path() / "scan.nrrd").lexically_normal());
  ASSERT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[0].definition->name, "load");
  EXPECT_EQ(c.stages[0].options.text("format"), "nrrd");
  EXPECT_FALSE(c.stages[0].options.has("spacing"));
  EXPECT_EQ(c.stages[1].options.integer("bin_width_hu"), 5);
  EXPECT_EQ(c.stages[1].options.text("histogram_file"), "hu_histogram.csv");
}

// Ten anchors, each a list of nine aliases of the one before: 300 bytes that expand to 9^10 nodes. Every
// walk over the document would visit each of them; the reader counts them first and stops at the bound.
std::string alias_bomb() {
  std::string yaml = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int n = 1; n < 10; ++n) {
    yaml += "a" + std::to_string(n) + ": &a" + std::to_string(n) + " [";
    for (int m = 0; m < 9; ++m) yaml += std::string(m ? ", " : "") + "*a" + std::to_string(n - 1);
    yaml += "]\n";
  }
  return yaml;
}

TEST_F(PipelineConfigTest, AliasExpansionIsBounded) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = error_of(std::string(kGood) + alias_bomb());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  EXPECT_THAT(e, HasSubstr("p.yaml:"));
  EXPECT_THAT(e, HasSubstr("expands to more than 100000 nodes"));
  // The same aliases as options: refused at the same bound, not walked.
  EXPECT_THAT(error_of(alias_bomb() + "pipeline: r\ninput: scan.nrrd\nstages:\n  load: *a9\n"),
              HasSubstr("expands to more than 100000 nodes"));
  // Aliases that stay small are YAML as usual.
  PipelineConfig c =
      load_pipeline(write("pipeline: &n reconstruct\ndescription: *n\ninput: scan.nrrd\nstages:\n"
                          "  load: {format: nrrd}\n  hu_statistics: {bin_width_hu: 7}\n"));
  EXPECT_EQ(c.description, "reconstruct");
  EXPECT_EQ(c.stages[1].options.integer("bin_width_hu"), 7);
}

TEST_F(PipelineConfigTest, DocumentSizeAndNestingAreBounded) {
  // 1 MiB and more: refused before it is parsed, naming the size and the limit.
  std::string big = kGood;
  big += "description: \"" + std::string(1u << 20, 'x') + "\"\n";
  const std::string e = error_of(big);
  EXPECT_THAT(e, HasSubstr("p.yaml: " + std::to_string(big.size()) + " bytes"));
  EXPECT_THAT(e, HasSubstr("limit of 1048576 bytes"));
  EXPECT_THAT(error_of(std::string(kGood) + "description: " + std::string(100, '[') + std::string(100, ']') + "\n"),
              HasSubstr("nested more than 64 deep"));
}

TEST_F(PipelineConfigTest, HashIsStableAndFollowsOptions) {
  std::string h1 = load_pipeline(write(kGood)).hash();
  EXPECT_EQ(load_pipeline(write(kGood)).hash(), h1);
  ConfigOverrides o;
  o.sets = {"hu_statistics.bin_width_hu=6"};
  EXPECT_NE(load_pipeline(write(kGood), o).hash(), h1);
}

TEST_F(PipelineConfigTest, ResolvedYamlReadsBackToTheSameConfig) {
  PipelineConfig c = load_pipeline(write(kGood));
  auto again = dir_ / "resolved.yaml";
  ivorybill::testing::write_text(again, c.resolved_yaml());
  EXPECT_EQ(load_pipeline(again).hash(), c.hash());
}

TEST_F(PipelineConfigTest, UnknownKeySuggestsTheNearestWithFileAndLine) {
  std::string e =
      error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  hu_statistics:\n    bin_widht_hu: 5\n  load: {}\n");
  EXPECT_THAT(
      e,
      HasSubstr(
          "p.yaml:5: stages.hu_statistics.bin_widht_hu: unknown option 'bin_widht_hu' (did you mean bin_width_hu?)"));
  // The stage order problem is reported in the same message.
  EXPECT_THAT(e, HasSubstr("needs 'volume'"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  lod: {}\n"), HasSubstr("did you mean load?"));
  EXPECT_THAT(error_of("pipeline: r\ninptu: scan.nrrd\nstages:\n  load: {}\n"), HasSubstr("did you mean input?"));
}

TEST_F(PipelineConfigTest, WrongTypesAreNotCoerced) {
  std::string e =
      error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics:\n    bin_width_hu: \"5\"\n");
  EXPECT_THAT(
      e,
      HasSubstr("p.yaml:6: stages.hu_statistics.bin_width_hu: got the quoted string \"5\"; expected a whole number"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {bin_width_hu: 2.5}\n"),
              HasSubstr("got '2.5'; expected a whole number between 1 and 4096 HU"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {spacing: \"0.5\"}\n"),
              HasSubstr("expected a list of three numbers"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {format: no}\n"),
              HasSubstr("expected one of auto, nrrd"));
}

TEST_F(PipelineConfigTest, OutOfRangeValuesNameTheLimits) {
  std::string e = error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {bin_width_hu: 0}\n");
  EXPECT_THAT(e,
              HasSubstr("stages.hu_statistics.bin_width_hu: got '0'; expected a whole number between 1 and 4096 HU"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {spacing: [0.2, -1, 0.5]}\n"),
              HasSubstr("between 0.0001 and 100 mm"));
}

TEST_F(PipelineConfigTest, DuplicateKeysAreErrors) {
  std::string e = error_of(
      "pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics:\n    bin_width_hu: 5\n    bin_width_hu: "
      "6\n");
  EXPECT_THAT(e, HasSubstr("p.yaml:7: stages.hu_statistics.bin_width_hu: duplicate key (first given on line 6)"));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\ninput: other.nrrd\nstages:\n  load: {}\n"),
              HasSubstr("duplicate key"));
}

// Found by fuzzing (tests/fuzz/fuzz_pipeline_config.cpp): a byte that is not UTF-8 in a string was accepted and
// then stopped the config's hash with nlohmann::json's type_error, an exception no caller expects.
TEST_F(PipelineConfigTest, TextThatIsNotUtf8IsAConfigErrorNamingLineAndColumn) {
  EXPECT_THAT(error_of("pipeline: reconstruct\ndescription: caf\xff\ninput: scan.nrrd\nstages:\n  load: {}\n"),
              HasSubstr("p.yaml:2: byte 0xFF at column 17 is not UTF-8 text"));
  // Overlong forms and surrogates are not UTF-8 either; the same text in real UTF-8 is read.
  EXPECT_THAT(error_of("pipeline: \xc0\xaf\ninput: scan.nrrd\nstages:\n  load: {}\n"),
              HasSubstr("p.yaml:1: byte 0xC0 at column 11"));
  EXPECT_THAT(error_of("pipeline: \xed\xa0\x80\ninput: scan.nrrd\nstages:\n  load: {}\n"),
              HasSubstr("p.yaml:1: byte 0xED at column 11"));
  const PipelineConfig c =
      load_pipeline(write("pipeline: reconstruct\ndescription: caf\xc3\xa9 \xf0\x9f\x90\xa6\ninput: scan.nrrd\n"
                          "stages:\n  load: {}\n"));
  EXPECT_EQ(c.description, "caf\xc3\xa9 \xf0\x9f\x90\xa6");
  EXPECT_EQ(c.hash().size(), 64u);
}

TEST_F(PipelineConfigTest, APathTheFileSystemRefusesIsAConfigError) {
  const std::string long_name(300, 'i');
  EXPECT_THAT(error_of("pipeline: r\ninput: " + long_name + ".nrrd\nstages:\n  load: {}\n"), HasSubstr(long_name));
  EXPECT_THAT(error_of("pipeline: r\ninput: scan.nrrd\ntruth: " + long_name + ".json\nstages:\n  load: {}\n"),
              HasSubstr(long_name));
}

TEST_F(PipelineConfigTest, MissingInputAndMissingFields) {
  EXPECT_THAT(error_of("pipeline: r\ninput: nowhere.nrrd\nstages:\n  load: {}\n"),
              HasSubstr("p.yaml:2: input: " + (dir_.path() / "nowhere.nrrd").string() + " does not exist"));
  std::string e = error_of("input: scan.nrrd\n");
  EXPECT_THAT(e, HasSubstr("pipeline: missing"));
  EXPECT_THAT(e, HasSubstr("stages: missing"));
  EXPECT_THROW(load_pipeline(dir_ / "absent.yaml"), ConfigError);
  EXPECT_THAT(error_of("pipeline: [unclosed\n"), HasSubstr("not valid YAML"));
}

TEST_F(PipelineConfigTest, OutputFileMustStayInsideTheRunDirectory) {
  EXPECT_THAT(
      error_of(
          "pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {histogram_file: ../../etc/h.csv}\n"),
      HasSubstr("leaves the run directory"));
  EXPECT_THAT(
      error_of("pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {histogram_file: /var/h.csv}\n"),
      HasSubstr("is an absolute path"));
}

TEST_F(PipelineConfigTest, SetOverridesAndInputOverride) {
  ivorybill::testing::write_text(dir_ / "other.nrrd", "");
  ConfigOverrides o;
  o.input = dir_ / "other.nrrd";
  o.sets = {"hu_statistics.bin_width_hu=20", "load.spacing=[0.26, 0.26, 0.518]"};
  PipelineConfig c = load_pipeline(write(kGood), o);
  EXPECT_EQ(c.input.filename(), "other.nrrd");
  EXPECT_EQ(c.stages[1].options.integer("bin_width_hu"), 20);
  EXPECT_DOUBLE_EQ(c.stages[0].options.triplet("spacing").z, 0.518);
  EXPECT_EQ(c.stages[1].set_at.at("bin_width_hu").text(), "--set hu_statistics.bin_width_hu=20");

  o.sets = {"hu_statistics.bin_width_hu=\"5\""};
  EXPECT_THAT(
      error_of(kGood, o),
      HasSubstr("--set hu_statistics.bin_width_hu=\"5\": stages.hu_statistics.bin_width_hu: got the quoted string"));
  o.sets = {"hu_stats.bin_width_hu=5"};
  EXPECT_THAT(error_of(kGood, o), HasSubstr("did you mean hu_statistics?"));
  o.sets = {"no_equals_sign"};
  EXPECT_THAT(error_of(kGood, o), HasSubstr("expected stage.key=value"));
}

TEST_F(PipelineConfigTest, SetOnAFamilyNameSetsEveryStageOfThatFamily) {
  const std::string surfaces =
      "pipeline: r\ninput: scan.nrrd\nstages:\n  load: {}\n  thresholds: {}\n  skin_mask: {}\n  bone_mask: {}\n"
      "  skin_surface: {}\n  skeleton_surface: {}\n";
  ConfigOverrides o;
  o.sets = {"surface.method=openvdb", "skin_surface.smoothing_iterations=5"};
  PipelineConfig c = load_pipeline(write(surfaces), o);
  ASSERT_EQ(c.stages.size(), 6u);
  EXPECT_EQ(c.stages[4].options.text("method"), "openvdb");
  EXPECT_EQ(c.stages[5].options.text("method"), "openvdb");
  EXPECT_EQ(c.stages[4].options.integer("smoothing_iterations"), 5);
  EXPECT_EQ(c.stages[5].options.integer("smoothing_iterations"), 20);
  // A bad value is reported for each stage it reaches; a family nobody has is an unknown stage.
  o.sets = {"surface.method=marching_squares"};
  EXPECT_THAT(error_of(surfaces, o), HasSubstr("stages.skeleton_surface.method"));
  o.sets = {"tiling.method=openvdb"};
  EXPECT_THAT(error_of(surfaces, o), HasSubstr("unknown stage of this pipeline 'tiling'"));
}

}  // namespace
}  // namespace ivorybill::pipeline
