#include "hair/params.h"

#include <gtest/gtest.h>

#include <map>

namespace hair {
namespace {

TEST(Params, DefaultsAreThoseOfTheSpec) {
  const Params p;
  std::map<std::string, ParamValue> values;
  for (const ParamEntry& e : param_entries(p)) values[std::string(e.key)] = e.value;
  EXPECT_EQ(values.size(), 28u);
  EXPECT_EQ(std::get<std::string>(values["radius_mode"]), "computed");
  EXPECT_EQ(std::get<double>(values["radius"]), 1.0);
  EXPECT_EQ(std::get<double>(values["radius_scale"]), 1.5);
  EXPECT_EQ(std::get<double>(values["radius_scale_relaxed"]), 3.0);
  EXPECT_EQ(std::get<std::int64_t>(values["spacing_neighbors"]), 3);
  EXPECT_EQ(std::get<double>(values["max_angle"]), 0.5);
  EXPECT_EQ(std::get<double>(values["max_angle_relaxed"]), 1.5708);
  EXPECT_EQ(std::get<double>(values["min_length_ratio"]), 0.5);
  EXPECT_EQ(std::get<double>(values["min_length_ratio_relaxed"]), 0.0);
  EXPECT_EQ(std::get<bool>(values["use_max_length_ratio"]), false);
  EXPECT_EQ(std::get<double>(values["max_length_ratio"]), 3.0);
  EXPECT_EQ(std::get<double>(values["max_length_ratio_relaxed"]), 6.0);
  EXPECT_EQ(std::get<std::int64_t>(values["max_guides"]), 4);
  EXPECT_EQ(std::get<std::int64_t>(values["iterations"]), 3);
  EXPECT_EQ(std::get<std::string>(values["mode"]), "swing_slide");
  EXPECT_EQ(std::get<bool>(values["preserve_length"]), true);
  EXPECT_EQ(std::get<std::string>(values["extrapolation"]), "polynomial");
  EXPECT_EQ(std::get<bool>(values["use_twist"]), false);
  EXPECT_EQ(std::get<double>(values["twist"]), 0.0);
  EXPECT_EQ(std::get<std::string>(values["twist_extension"]), "extrapolate");
  EXPECT_EQ(std::get<double>(values["tightening"]), 0.0);
  EXPECT_EQ(std::get<double>(values["fps"]), 24.0);
  EXPECT_EQ(std::get<std::string>(values["uncaptured"]), "separate");
  EXPECT_EQ(std::get<std::string>(values["debug"]), "none");
  EXPECT_TRUE(std::get<std::vector<std::int64_t>>(values["debug_ids"]).empty());
  EXPECT_EQ(std::get<std::int64_t>(values["frame_neighbors"]), 6);
  EXPECT_EQ(std::get<std::string>(values["velocity_source"]), "attribute");
  EXPECT_EQ(std::get<std::string>(values["weight_kernel"]), "shepard");
  EXPECT_EQ(validate(p), "");
}

TEST(Params, SetParamRoundTripsEveryKey) {
  Params p;
  EXPECT_EQ(set_param(p, "mode", std::string("translate")), "");
  EXPECT_EQ(p.mode, DeformMode::Translate);
  EXPECT_EQ(set_param(p, "radius", std::int64_t{2}), "");  // an int for a real key is fine
  EXPECT_EQ(p.radius, 2.0);
  EXPECT_EQ(set_param(p, "debug_ids", std::vector<std::int64_t>{3, 17}), "");
  EXPECT_EQ(p.debug_ids.size(), 2u);
  Params copy;
  for (const ParamEntry& e : param_entries(p))
    EXPECT_EQ(set_param(copy, e.key, e.value), "") << e.key;
  EXPECT_EQ(copy.mode, DeformMode::Translate);
  EXPECT_EQ(copy.radius, 2.0);
}

TEST(Params, ErrorsNameTheKey) {
  Params p;
  EXPECT_NE(set_param(p, "max_guidez", std::int64_t{3}).find("'max_guidez'"), std::string::npos);
  EXPECT_NE(set_param(p, "mode", std::string("swing")).find("'mode'"), std::string::npos);
  EXPECT_NE(set_param(p, "use_twist", std::int64_t{1}).find("'use_twist'"), std::string::npos);
  EXPECT_NE(set_param(p, "max_guides", 2.5).find("'max_guides'"), std::string::npos);
}

TEST(Params, ValidateRejectsEachOutOfRangeValue) {
  struct Case {
    const char* key;
    ParamValue value;
  };
  const Case cases[] = {{"radius", 0.0},
                        {"radius_scale", -1.0},
                        {"max_angle", 3.2},
                        {"max_angle_relaxed", -0.1},
                        {"min_length_ratio", -1.0},
                        {"max_length_ratio", 0.0},
                        {"tightening", 1.5},
                        {"fps", 0.0},
                        {"max_guides", std::int64_t{0}},
                        {"iterations", std::int64_t{0}},
                        {"frame_neighbors", std::int64_t{2}},
                        {"spacing_neighbors", std::int64_t{0}},
                        {"twist", std::numeric_limits<double>::infinity()}};
  for (const Case& c : cases) {
    Params p;
    ASSERT_EQ(set_param(p, c.key, c.value), "") << c.key;
    const std::string error = validate(p);
    EXPECT_NE(error.find(std::string("'") + c.key + "'"), std::string::npos)
        << c.key << ": " << error;
  }
}

TEST(Params, WarnsWhenARelaxedValueIsStricter) {
  Params p;
  EXPECT_TRUE(param_warnings(p).empty());
  p.max_angle_relaxed = 0.1;
  const auto w = param_warnings(p);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("max_angle_relaxed"), std::string::npos);
}

}  // namespace
}  // namespace hair
