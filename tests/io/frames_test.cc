#include "hair/io/frames.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "hair/io/error.h"
#include "hair/io/params_io.h"

namespace hair::io {
namespace {

TEST(Frames, ExpandsEveryTokenForm) {
  EXPECT_EQ(expand_frame_path("a.$F4.bgeo.sc", 7), "a.0007.bgeo.sc");
  EXPECT_EQ(expand_frame_path("a.$F.obj", 12), "a.12.obj");
  EXPECT_EQ(expand_frame_path("a.####.vtp", 3), "a.0003.vtp");
  EXPECT_EQ(expand_frame_path("a.##.vtp", 123), "a.123.vtp");
  EXPECT_EQ(expand_frame_path("$F2/x.$F2", 5), "05/x.05");
  EXPECT_EQ(expand_frame_path("a.$F4", -3), "a.-0003");
  EXPECT_EQ(expand_frame_path("static.obj", 3), "static.obj");
  EXPECT_TRUE(has_frame_token("x.$F"));
  EXPECT_FALSE(has_frame_token("x.$G"));
}

TEST(Frames, CollectionPathDropsTheFrameToken) {
  EXPECT_EQ(collection_path_for("out/vtk/groom.$F4.vtp"), std::filesystem::path("out/vtk/groom.pvd"));
  EXPECT_EQ(collection_path_for("a/seq_####.vtp"), std::filesystem::path("a/seq.pvd"));
  EXPECT_EQ(collection_path_for("one.vtp"), std::filesystem::path("one.pvd"));
}

TEST(Frames, ParsesRanges) {
  EXPECT_EQ(parse_frame_range("1-4"), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(parse_frame_range("1-10x4"), (std::vector<int>{1, 5, 9}));
  EXPECT_EQ(parse_frame_range("7"), (std::vector<int>{7}));
  EXPECT_EQ(parse_frame_range("-2-1"), (std::vector<int>{-2, -1, 0, 1}));
  EXPECT_THROW(parse_frame_range("5-1"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("1-5x0"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("a-b"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range(""), std::invalid_argument);
}

TEST(ParamsIo, JsonAndOverridesApplyInOrder) {
  Params p;
  apply_params_json(R"({"mode": "translate", "max_guides": 6, "radius": 2, "debug_ids": [3, 17]})",
                    "p.json", p);
  EXPECT_EQ(p.mode, DeformMode::Translate);
  EXPECT_EQ(p.max_guides, 6);
  EXPECT_EQ(p.radius, 2.0);
  apply_param_override("mode=swing_pinned", p);
  apply_param_override("use_twist=true", p);
  apply_param_override("debug_ids=1,2,250", p);
  apply_param_override("twist=0.25", p);
  EXPECT_EQ(p.mode, DeformMode::SwingPinned);
  EXPECT_TRUE(p.use_twist);
  EXPECT_EQ(p.debug_ids, (std::vector<std::int64_t>{1, 2, 250}));
  EXPECT_EQ(p.twist, 0.25);
  Params back;
  apply_params_json(params_to_json(p), "printed", back);
  EXPECT_EQ(params_to_json(back), params_to_json(p));
}

TEST(ParamsIo, BadInputNamesTheKey) {
  Params p;
  const auto json_error = [&](const char* text) {
    try {
      apply_params_json(text, "p.json", p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(json_error(R"({"max_guidez": 3})").find("'max_guidez'"), std::string::npos);
  EXPECT_NE(json_error(R"({"mode": 3})").find("'mode'"), std::string::npos);
  EXPECT_NE(json_error(R"([1])").find("p.json"), std::string::npos);
  EXPECT_NE(json_error(R"({"mode": )").find("invalid JSON"), std::string::npos);
  EXPECT_THROW(apply_param_override("max_guides=two", p), std::invalid_argument);
  EXPECT_THROW(apply_param_override("nokey=1", p), std::invalid_argument);
  EXPECT_THROW(apply_param_override("novalue", p), std::invalid_argument);
}

}  // namespace
}  // namespace hair::io
