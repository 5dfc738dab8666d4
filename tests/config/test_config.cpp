#include <gtest/gtest.h>

#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <type_traits>

#include "divsnav/config/diagnostics.h"
#include "divsnav/config/table_reader.h"
#include "divsnav/config/table_writer.h"
#include "divsnav/core/params.h"
#include "divsnav/nav/nav_params.h"

namespace divsnav::config {
namespace {

auto divsParams(core::DivsParams& p) {
  return [&p](auto&& visit) { core::forEachParam(p, visit); };
}
auto navParams(nav::NavParams& p) {
  return [&p](auto&& visit) { nav::forEachNavParam(p, visit); };
}

/// Reads \a text's table \a table into \a params through \a for_each; the error or "".
template <typename MakeForEach, typename Params>
std::string readError(const std::string& text, const char* table, Params& params,
                      MakeForEach make) {
  Diagnostics diagnostics("c.toml");
  const std::optional<toml::table> root = parse(text, diagnostics);
  if (root) {
    const toml::table* t = (*root)[table].as_table();
    EXPECT_NE(t, nullptr) << text;
    if (t != nullptr) {
      readParams(*t, table, diagnostics, make(params));
    }
  }
  return diagnostics.error() ? diagnostics.error()->message : "";
}

std::string divsError(const std::string& text) {
  core::DivsParams p;
  return readError(text, "divs", p, divsParams);
}
std::string controlError(const std::string& text) {
  nav::NavParams p;
  return readError(text, "control", p, navParams);
}

TEST(ConfigReader, KnownKeysAreRead) {
  // GIVEN a [divs] and a [control] table with a number, an integer, an enum and a bool
  core::DivsParams divs;
  nav::NavParams control;
  // WHEN they are read
  EXPECT_EQ(
      readError("[divs]\nw = 12\nq = 0.02\nselection = \"argmax\"\n", "divs", divs, divsParams),
      "");
  EXPECT_EQ(readError("[control]\nmode = \"continuous\"\nstabilize = false\nground_bins = 0\n",
                      "control", control, navParams),
            "");
  // THEN each lands in its field and the rest keep their defaults
  EXPECT_EQ(divs.window_frames, 12);
  EXPECT_DOUBLE_EQ(divs.selection_distance_m, 0.02);
  EXPECT_EQ(divs.selection, core::ShiftSelection::kArgmax);
  EXPECT_EQ(divs.bins, 50);
  EXPECT_EQ(control.mode, nav::ControlMode::kContinuous);
  EXPECT_FALSE(control.stabilize);
  EXPECT_EQ(control.ground.bins, 0);
  EXPECT_DOUBLE_EQ(control.maneuver_length_m, 0.3);
}

TEST(ConfigReader, UnknownKeyNamesItsLine) {
  // GIVEN a misspelt key on line 3 THEN the error names the file, the line and the key
  EXPECT_EQ(divsError("[divs]\nw = 25\nwindow = 3\n"), "c.toml:3: unknown key divs.window");
  EXPECT_EQ(controlError("[control]\n\n\nstabilise = true\n"),
            "c.toml:4: unknown key control.stabilise");
}

TEST(ConfigReader, OutOfRangeNamesItsLineAndRange) {
  EXPECT_EQ(divsError("[divs]\nw = 0\n"), "c.toml:2: divs.w = 0 is outside [1, 255]");
  EXPECT_EQ(divsError("[divs]\n\nq = 20.0\n"), "c.toml:3: divs.q = 20 is outside [0.0001, 10]");
  EXPECT_EQ(controlError("[control]\nground_far = 0.1\n"),
            "c.toml:2: control.ground_far = 0.1 is outside [0.2, 100]");
  EXPECT_EQ(controlError("[control]\nestimate_blend = nan\n"),
            "c.toml:2: control.estimate_blend = nan is outside [0, 1]");
}

TEST(ConfigReader, WrongTypesAreRefused) {
  EXPECT_EQ(divsError("[divs]\nw = 2.5\n"), "c.toml:2: divs.w must be an integer");
  EXPECT_EQ(divsError("[divs]\nq = \"small\"\n"), "c.toml:2: divs.q must be a number");
  EXPECT_EQ(controlError("[control]\nmode = 2\n"),
            "c.toml:2: control.mode must be open_loop, paper or continuous");
}

TEST(ConfigReader, BoolsAreTrueOrFalseOnly) {
  // GIVEN stabilize spelt as TOML booleans THEN both are read
  nav::NavParams p;
  EXPECT_EQ(readError("[control]\nstabilize = false\n", "control", p, navParams), "");
  EXPECT_FALSE(p.stabilize);
  EXPECT_EQ(readError("[control]\nstabilize = true\n", "control", p, navParams), "");
  EXPECT_TRUE(p.stabilize);
  // AND the old 0/1 spelling and strings are refused with their line
  EXPECT_EQ(controlError("[control]\nstabilize = 1\n"),
            "c.toml:2: control.stabilize must be true or false");
  EXPECT_EQ(controlError("[control]\nstabilize = \"yes\"\n"),
            "c.toml:2: control.stabilize must be true or false");
}

TEST(ConfigReader, EnumBadSpellingListsTheAcceptedOnes) {
  EXPECT_EQ(controlError("[control]\nmode = \"magic\"\n"),
            "c.toml:2: control.mode must be open_loop, paper or continuous");
  EXPECT_EQ(divsError("[divs]\nselection = \"best\"\n"),
            "c.toml:2: divs.selection must be hill_climb or argmax");
  EXPECT_EQ(divsError("[divs]\ncorrespondence = \"Time\"\n"),
            "c.toml:2: divs.correspondence must be distance, time, index or visual");
}

TEST(ConfigReader, SyntaxErrorsNameTheirLine) {
  const std::string error = divsError("[divs]\nw = 1\nd = \n");
  EXPECT_EQ(error.rfind("c.toml:3: ", 0), 0U) << error;
}

TEST(ConfigReader, MissingFileIsOneError) {
  Diagnostics diagnostics("/nonexistent/c.toml");
  EXPECT_FALSE(parseFile(diagnostics).has_value());
  ASSERT_TRUE(diagnostics.error().has_value());
  EXPECT_EQ(diagnostics.error()->message, "/nonexistent/c.toml: cannot open the file");
}

TEST(ConfigReader, TheFirstErrorWinsAndLaterReadsDoNothing) {
  // GIVEN a table with a bad value on line 2 and an unknown key on line 3
  Diagnostics diagnostics("c.toml");
  const auto root = parse("[t]\na = \"x\"\nzz = 1\nb = 4\n", diagnostics);
  ASSERT_TRUE(root.has_value());
  TableReader r(*(*root)["t"].as_table(), "t", diagnostics);
  double a = 1.0;
  int b = 1;
  // WHEN a fails and b is read after it
  r.number("a", a, 0.0, 10.0);
  r.integer("b", b, 0, 10);
  r.finish();
  // THEN only the first error is reported and b is left alone
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(diagnostics.error()->message, "c.toml:2: t.a must be a number");
  EXPECT_EQ(b, 1);
  EXPECT_EQ(r.take("b"), nullptr);
}

/// Moves every parameter away from its default, within its range.
struct Perturb {
  void operator()(const core::ParamInfo& info, int& v) const {
    v = v < static_cast<int>(info.max) ? v + 1 : v - 1;
  }
  void operator()(const core::ParamInfo& info, double& v) const {
    v = info.min + (info.max - info.min) * 0.3719;
  }
  void operator()(const core::ParamInfo& /*info*/, bool& v) const { v = !v; }
  template <typename Enum>
  requires std::is_enum_v<Enum>
  void operator()(const core::ParamInfo& info, Enum& v) const {
    v = static_cast<Enum>(info.spellings.size() - 1);
  }
};

template <typename Params, typename MakeForEach>
void expectRoundTrip(const char* table, MakeForEach make) {
  // GIVEN a parameter set with every value changed from its default
  Params changed;
  make(changed)(Perturb{});
  Params defaults;
  const std::string default_text = writeParams(table, make(defaults));
  // WHEN it is printed and the text parsed into a default set
  const std::string text = writeParams(table, make(changed));
  Params back;
  EXPECT_EQ(readError(text, table, back, make), "") << text;
  // THEN the set read back prints the same: every value survived, to the last bit
  EXPECT_EQ(writeParams(table, make(back)), text);
  EXPECT_NE(text, default_text);
}

TEST(ConfigWriter, PrintThenParseGivesTheSameParameters) {
  expectRoundTrip<core::DivsParams>("divs", divsParams);
  expectRoundTrip<nav::NavParams>("control", navParams);
  // AND the defaults, as --print-config shows them, read back as the defaults
  nav::NavParams back;
  back.mode = nav::ControlMode::kOpenLoop;
  back.stabilize = false;
  nav::NavParams defaults;
  EXPECT_EQ(readError(writeParams("control", navParams(defaults)), "control", back, navParams), "");
  EXPECT_EQ(back.mode, nav::ControlMode::kPaper);
  EXPECT_TRUE(back.stabilize);
}

TEST(ConfigWriter, EachKeyCarriesItsDescriptionRangeAndUnit) {
  core::DivsParams divs;
  const std::string text = writeParams("divs", divsParams(divs));
  EXPECT_EQ(text.rfind("[divs]\n", 0), 0U) << text;
  EXPECT_NE(text.find("# binary images averaged into a change image (eq. 6)\n"
                      "# integer in [1, 255] frames\n"
                      "w = 25\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("# real in [1e-04, 10] m\nq = 0.015\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# one of \"hill_climb\", \"argmax\"\nselection = \"hill_climb\"\n"),
            std::string::npos)
      << text;
  nav::NavParams nav;
  const std::string control = writeParams("control", navParams(nav));
  EXPECT_NE(control.find("# true or false\nstabilize = true\n"), std::string::npos) << control;
  EXPECT_NE(control.find("heading_gain = 2.0\n"), std::string::npos) << control;
}

TEST(ConfigDescriptors, NavKindsMatchTheirFieldsAndNamesAreUnique) {
  nav::NavParams p;
  std::set<std::string> names;
  int count = 0;
  nav::forEachNavParam(p, [&](const core::ParamInfo& info, auto& value) {
    using Value = std::decay_t<decltype(value)>;
    ++count;
    names.insert(std::string(info.name));
    EXPECT_EQ(info.kind, core::paramKindOf<Value>()) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
    if constexpr (std::is_enum_v<Value>) {
      for (std::size_t i = 0; i < info.spellings.size(); ++i) {
        EXPECT_EQ(nav::toString(static_cast<Value>(i)), info.spellings[i]) << info.name;
      }
    }
  });
  EXPECT_EQ(names.size(), static_cast<std::size_t>(count));
  EXPECT_EQ(names.count("mode"), 1U);
  EXPECT_EQ(names.count("stabilize"), 1U);
}

}  // namespace
}  // namespace divsnav::config
