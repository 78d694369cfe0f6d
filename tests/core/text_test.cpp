#include "core/text.h"

#include <gtest/gtest.h>

namespace ivorybill {
namespace {

TEST(Text, EditDistance) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("same", "same"), 0u);
}

TEST(Text, NearestWordSuggestsTyposOnly) {
  std::vector<std::string> keys{"bin_width_hu", "percentiles", "output"};
  EXPECT_EQ(nearest_word("bin_widht_hu", keys), "bin_width_hu");
  EXPECT_EQ(nearest_word("percentile", keys), "percentiles");
  EXPECT_EQ(nearest_word("completely_else", keys), "");
  EXPECT_EQ(nearest_word("hu_stats", {"load", "hu_statistics"}), "hu_statistics");  // abbreviation
}

}  // namespace
}  // namespace ivorybill
