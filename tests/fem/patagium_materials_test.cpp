// The patagium's materials file: the shipped one is the in-code defaults to 1e-12, and every kind of bad input
// is refused with the file, the material, the field and the value named.
#include "fem/patagium_materials.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::fem {
namespace {

void expect_same(const NeoHookean& read, const NeoHookean& in_code) {
  EXPECT_EQ(read.name, in_code.name);
  EXPECT_NEAR(read.c10_mpa, in_code.c10_mpa, 1e-12 * in_code.c10_mpa) << in_code.name;
  EXPECT_NEAR(read.d1_per_mpa, in_code.d1_per_mpa, 1e-12 * in_code.d1_per_mpa) << in_code.name;
  EXPECT_NEAR(read.shear_modulus_mpa(), in_code.shear_modulus_mpa(), 1e-12 * in_code.shear_modulus_mpa());
  EXPECT_NEAR(read.bulk_modulus_mpa(), in_code.bulk_modulus_mpa(), 1e-12 * in_code.bulk_modulus_mpa());
  EXPECT_EQ(read.source.rfind("[E]", 0), 0u) << read.source;
}

TEST(PatagiumMaterials, ShippedFileIsTheInCodeDefaults) {
  const PatagiumMaterials read =
      read_patagium_materials(ivorybill::testing::source_dir() / "configs/materials/patagium.yaml");
  const PatagiumMaterials in_code;
  expect_same(read.skin, in_code.skin);
  expect_same(read.ligament_elastic, in_code.ligament_elastic);
  expect_same(read.ligament_collagen, in_code.ligament_collagen);
  // mu 0.2, 1/3 and 100 MPa; K = 50 mu each.
  EXPECT_NEAR(read.skin.shear_modulus_mpa(), 0.2, 1e-15);
  EXPECT_NEAR(read.ligament_collagen.bulk_modulus_mpa(), 5000.0, 1e-9);
  EXPECT_NE(read.skin.source.find("Skulborstad"), std::string::npos) << read.skin.source;
  PatagiumModelOptions o;
  o.materials = read;
  EXPECT_EQ(o.validate(), "");
}

const char* kValid = R"(units: mm, N, MPa
SKIN:
  mu_mpa: 0.5
  k_mpa: 25
  source: "[E] test"
LIG_ELASTIC:
  mu_mpa: 1
  k_mpa: 50
  source: "[E] test"
LIG_COLLAGEN:
  mu_mpa: 200
  k_mpa: 1.0e4
  source: "[Q] test"
)";

// kValid with `from` replaced by `to` (once).
std::string with(const std::string& from, const std::string& to) {
  std::string s = kValid;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

// The message of the InvalidInputError reading `text` throws (empty when none is thrown).
std::string refusal(const std::string& text) {
  try {
    patagium_materials_from_yaml(text, "mats.yaml");
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "";
}

void expect_in(const std::string& message, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(message.empty()) << "expected InvalidInputError";
  EXPECT_EQ(message.rfind("mats.yaml: ", 0), 0u) << message;
  for (const char* p : parts) EXPECT_NE(message.find(p), std::string::npos) << "'" << p << "' not in: " << message;
}

TEST(PatagiumMaterials, OwnValuesAreConvertedToTheLawsConstants) {
  const PatagiumMaterials m = patagium_materials_from_yaml(kValid, "mats.yaml");
  EXPECT_EQ(m.skin.c10_mpa, 0.25);
  EXPECT_EQ(m.skin.d1_per_mpa, 2.0 / 25.0);
  EXPECT_EQ(m.ligament_elastic.c10_mpa, 0.5);
  EXPECT_EQ(m.ligament_elastic.d1_per_mpa, 0.04);
  EXPECT_EQ(m.ligament_collagen.c10_mpa, 100.0);
  EXPECT_EQ(m.ligament_collagen.d1_per_mpa, 2e-4);
  EXPECT_EQ(m.ligament_collagen.source, "[Q] test");
  EXPECT_EQ(m.ligament_collagen.name, "LIG_COLLAGEN");
}

TEST(PatagiumMaterials, MissingMaterialIsRefused) {
  std::string s = kValid;
  s = s.substr(0, s.find("LIG_ELASTIC:")) + s.substr(s.find("LIG_COLLAGEN:"));
  expect_in(refusal(s), {"material LIG_ELASTIC is missing"});
}

TEST(PatagiumMaterials, MissingFieldIsRefused) {
  expect_in(refusal(with("  k_mpa: 50\n", "")), {"LIG_ELASTIC", "k_mpa", "bulk modulus", "missing"});
  expect_in(refusal(with("  source: \"[Q] test\"\n", "")), {"LIG_COLLAGEN", "source is missing"});
  expect_in(refusal(with("units: mm, N, MPa\n", "")), {"units is missing"});
}

TEST(PatagiumMaterials, NonNumberIsRefused) {
  expect_in(refusal(with("mu_mpa: 0.5", "mu_mpa: 0.5abc")), {"SKIN.mu_mpa", "(line 3)", "'0.5abc' is not a number"});
  expect_in(refusal(with("mu_mpa: 0.5", "mu_mpa: 0x1A")), {"SKIN.mu_mpa", "'0x1A' is not a number"});
  expect_in(refusal(with("mu_mpa: 0.5", "mu_mpa: [0.5]")), {"SKIN.mu_mpa", "expected the shear modulus"});
  expect_in(refusal(with("k_mpa: 25", "k_mpa:")), {"SKIN.k_mpa", "expected the bulk modulus"});
}

TEST(PatagiumMaterials, ZeroNegativeOrNonFiniteModulusIsRefused) {
  expect_in(refusal(with("mu_mpa: 0.5", "mu_mpa: 0")), {"SKIN.mu_mpa", "mu_mpa = 0", "finite number > 0 MPa"});
  expect_in(refusal(with("mu_mpa: 200", "mu_mpa: -200")), {"LIG_COLLAGEN.mu_mpa", "mu_mpa = -200", "> 0"});
  expect_in(refusal(with("k_mpa: 50", "k_mpa: -0.0")), {"LIG_ELASTIC.k_mpa", "k_mpa = -0.0", "> 0"});
  expect_in(refusal(with("k_mpa: 50", "k_mpa: inf")), {"LIG_ELASTIC.k_mpa", "k_mpa = inf", "finite"});
  expect_in(refusal(with("k_mpa: 50", "k_mpa: nan")), {"LIG_ELASTIC.k_mpa", "k_mpa = nan", "finite"});
  expect_in(refusal(with("k_mpa: 50", "k_mpa: 1e400")), {"LIG_ELASTIC.k_mpa", "1e400"});
  // So small that D1 = 2 / K leaves double's range.
  expect_in(refusal(with("k_mpa: 50", "k_mpa: 1e-320")), {"LIG_ELASTIC", "out of a double's range"});
}

TEST(PatagiumMaterials, UnknownOrRepeatedKeyIsRefusedWithTheKnownOnes) {
  expect_in(refusal(with("  mu_mpa: 1\n", "  mu_mpaa: 1\n")),
            {"LIG_ELASTIC", "unknown key 'mu_mpaa'", "did you mean mu_mpa?", "known: mu_mpa, k_mpa, source"});
  expect_in(refusal(with("LIG_COLLAGEN:", "LIG_COLAGEN:")),
            {"top level", "unknown key 'LIG_COLAGEN'", "did you mean LIG_COLLAGEN?",
             "known: units, SKIN, LIG_ELASTIC, LIG_COLLAGEN"});
  expect_in(refusal(with("  k_mpa: 25\n", "  k_mpa: 25\n  k_mpa: 30\n")), {"SKIN", "'k_mpa' is given twice"});
}

TEST(PatagiumMaterials, WrongUnitsNotYamlOrNotUtf8IsRefused) {
  expect_in(refusal(with("units: mm, N, MPa", "units: m, N, Pa")), {"units", "'m, N, Pa'", "mm, N, MPa"});
  EXPECT_TRUE(refusal(with("units: mm, N, MPa", "units:   mm,N,  MPa")).empty());
  expect_in(refusal("SKIN: [unclosed"), {"not valid YAML"});
  expect_in(refusal("- a list"), {"expected a map"});
  expect_in(refusal(with("\"[E] test\"", "\"[E] caf\xe9\"")), {"not UTF-8"});
  expect_in(refusal(with("source: \"[E] test\"", "source: \"\"")), {"SKIN.source", "expected a text"});
}

TEST(PatagiumMaterials, FileTooLargeOrMissingIsRefused) {
  ivorybill::testing::ScratchDir dir;
  ivorybill::testing::write_text(dir / "big.yaml",
                                 std::string(kValid) + "# " + std::string(kMaxMaterialsFileBytes, 'x') + "\n");
  try {
    read_patagium_materials(dir / "big.yaml");
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("big.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at most 1048576 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_patagium_materials(dir / "none.yaml"), IOError);
  ivorybill::testing::write_text(dir / "ok.yaml", kValid);
  EXPECT_EQ(read_patagium_materials(dir / "ok.yaml").skin.c10_mpa, 0.25);
}

}  // namespace
}  // namespace ivorybill::fem
