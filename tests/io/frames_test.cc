#include "hair/io/frames.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hair/io/params_io.h"
#include "test_data.h"

namespace hair::io {
namespace {

using test::TempDir;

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
  EXPECT_EQ(collection_path_for("out/vtk/groom.$F4.vtp"),
            std::filesystem::path("out/vtk/groom.pvd"));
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

TEST(Frames, ListTextJoinsRunsOfConsecutiveFrames) {
  EXPECT_EQ(frame_list_text({}), "");
  EXPECT_EQ(frame_list_text({7}), "7");
  EXPECT_EQ(frame_list_text({1, 2, 3, 7, 9, 10}), "1-3, 7, 9-10");
  EXPECT_EQ(frame_list_text({-2, -1, 0, 5}), "-2-0, 5");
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

TEST(ParamsIo, BadInputNamesTheSourceAndTheKey) {
  Params p;
  // A bad key or value is a ParamError whatever its source; text that is not one JSON object
  // is a bad input file (IoError). Both name the file.
  const auto error = [&](const std::string& text) {
    try {
      apply_params_json(text, "p.json", p);
    } catch (const ParamError& e) {
      return "param: " + std::string(e.what());
    } catch (const IoError& e) {
      return "io: " + std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(R"({"max_guidez": 3})").rfind("param: p.json: ", 0), 0u);
  EXPECT_NE(error(R"({"max_guidez": 3})").find("'max_guidez'"), std::string::npos);
  EXPECT_NE(error(R"({"mode": 3})").find("'mode'"), std::string::npos);
  EXPECT_EQ(error(R"([1])").rfind("io: p.json: ", 0), 0u);
  // JSON errors in the project's words: where, what was wrong, what was expected.
  EXPECT_EQ(error(R"({"mode": )"),
            "io: p.json: invalid JSON at line 1, column 10: unexpected end of input; expected '[', "
            "'{', or a literal");
  EXPECT_EQ(error(R"({"radius": 1e309})"), "io: p.json: a number out of range '1e309'");
  EXPECT_EQ(error("{\"mode\": \"swing\xff\"}"),
            "io: p.json: invalid JSON at line 1, column 16: invalid string: ill-formed UTF-8 byte");
  // Whatever a file holds, a quoted excerpt is short and printable.
  EXPECT_EQ(error("{\"mode\": \"" + std::string(1000, 'x') + "\\u0001\"}"),
            "param: p.json: parameter 'mode': unknown value '" + std::string(40, 'x') +
                "...' (expected one of swing_slide, swing_pinned, translate)");
  EXPECT_THROW(apply_param_override("max_guides=two", p), ParamError);
  EXPECT_THROW(apply_param_override("nokey=1", p), ParamError);
  EXPECT_THROW(apply_param_override("novalue", p), ParamError);
}

TEST(ParamsIo, LoadParamsChecksRangesPerSource) {
  TempDir dir;
  const std::filesystem::path file = dir / "p.json";
  write_file_atomic(file, std::string(R"({"max_guides": 0})"));
  try {
    load_params(file, {});
    ADD_FAILURE() << "an out-of-range value in a file must throw";
  } catch (const ParamError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("'max_guides'"), std::string::npos) << e.what();
  }
  const std::vector<std::string> sets = {"max_guides=6", "tightening=2"};
  try {
    load_params("", sets);
    ADD_FAILURE() << "an out-of-range --set must throw";
  } catch (const ParamError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--set tightening=2: ", 0), 0u) << e.what();
  }
  write_file_atomic(file, std::string(R"({"max_guides": 6})"));
  const std::vector<std::string> override_it = {"max_guides=8"};
  EXPECT_EQ(load_params(file, override_it).max_guides, 8);
}

}  // namespace
}  // namespace hair::io
