#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

#include "divsnav/daemon/daemon_config.h"

namespace divsnav::daemon {
namespace {

/// Parses \a text as "t.toml"; the config, or std::nullopt with the error in \a error.
std::optional<DaemonConfig> parse(const std::string& text, std::string* error = nullptr) {
  config::Diagnostics diagnostics("t.toml");
  auto c = parseDaemonConfig(text, diagnostics);
  EXPECT_EQ(c.has_value(), diagnostics.ok());
  if (error != nullptr) {
    *error = diagnostics.error() ? diagnostics.error()->message : "";
  }
  return c;
}

std::string errorOf(const std::string& text) {
  std::string error;
  EXPECT_FALSE(parse(text, &error).has_value()) << text;
  return error;
}

std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A configuration with every key of the daemon's own tables, and some of the method's, away
/// from its default (and valid).
DaemonConfig nonDefaults() {
  DaemonConfig c;
  c.divs.window_frames = 20;
  c.divs.bins = 40;
  c.divs.correlation_window = 6;
  c.divs.selection_distance_m = 0.02;
  c.divs.otsu_region = core::OtsuRegion::kUpper;
  c.divs.correspondence = core::CorrespondenceMode::kVisual;
  c.nav.mode = nav::ControlMode::kContinuous;
  c.nav.stabilize = false;
  c.nav.correction_turn_rate_radps = 0.1;
  c.nav.low_confidence_distance_m = 2.25;
  c.nav.ground.bins = 24;
  c.nav.ground.camera_hfov_deg = 72.5;
  c.nav.ground.camera_height_m = 0.35;
  c.nav.ground.camera_pitch_deg = 12.0;
  c.nav.ground.camera_forward_m = 0.12;
  c.camera.device = "/dev/v4l/by-id/usb-Cam \"A\"\\B-video-index0\n\tü";
  c.camera.width_px = 320;
  c.camera.height_px = 240;
  c.camera.fps = 60;
  c.camera.pixel_format = CameraFormat::kMjpeg;
  c.can.interface = "vcan0";
  c.can.node_id = 7;
  c.can.heartbeat_timeout_ms = 500;
  c.can.encoder_timeout_ms = 40;
  c.can.command_timeout_ms = 150;
  c.can.geometry.left_wheel_radius_m = 0.0751;
  c.can.geometry.right_wheel_radius_m = 0.0749;
  c.can.geometry.track_width_m = 0.355;
  c.button.enabled = false;
  c.button.chip = "/dev/gpiochip1";
  c.button.line = GpioLine{0, "teach_button"};
  c.button.active_low = false;
  c.button.debounce_ms = 30;
  c.button.long_press_ms = 1500;
  c.led.enabled = true;
  c.led.chip = "gpiochip2";
  c.led.line = GpioLine{17, {}};
  c.led.active_low = true;
  c.led.slow_blink_hz = 0.5;
  c.led.fast_blink_hz = 8.0;
  c.loop.rate_hz = 100;
  c.loop.realtime = false;
  c.loop.command_priority = 90;
  c.loop.can_receive_priority = 85;
  c.loop.capture_priority = 65;
  c.loop.estimation_priority = 55;
  c.loop.button_priority = 45;
  c.safety.camera_stale_ms = 250;
  c.safety.odometry_stale_ms = 80;
  c.safety.low_confidence_time_s = 4.5;
  c.safety.recovery = RecoveryMode::kCommand;
  c.safety.zero_command_deadline_ms = 60;
  c.routes.checkpoint_m = 0.5;
  c.routes.max_route_length_m = 1200.0;
  c.start_check.enabled = false;
  c.start_check.min_score = 0.7;
  c.start_check.max_heading_deg = 12.5;
  c.start_check.heading_min_score = 0.5;
  c.start_check.search_deg = 25.0;
  c.start_check.frame_wait_s = 2.5;
  c.autostart.enabled = true;
  c.autostart.route = "corridor_2";
  c.autostart.delay_s = 12.5;
  c.autostart.wait_for_button = false;
  c.log.level = LogLevel::kDebug;
  return c;
}

// ---- config/divsd.toml and the printer ------------------------------------------------------

TEST(DaemonConfigFile, ShippedFileIsTheDefaults) {
  // GIVEN config/divsd.toml
  config::Diagnostics diagnostics(DIVSNAV_DEFAULT_CONFIG);
  // WHEN it is loaded
  const auto c = loadDaemonConfig(diagnostics);
  // THEN it is valid and equals the built-in defaults
  ASSERT_TRUE(c.has_value()) << diagnostics.error()->message;
  EXPECT_TRUE(*c == DaemonConfig{});
}

TEST(DaemonConfigFile, ShippedFileIsWhatPrintConfigShowsForTheDefaults) {
  // GIVEN the defaults printed as --print-config prints them
  const std::string printed = printDaemonConfig(DaemonConfig{});
  // THEN config/divsd.toml is exactly that text: its comments, ranges and values cannot drift
  // from the key lists in daemon_config.cpp
  const std::string shipped = fileText(DIVSNAV_DEFAULT_CONFIG);
  if (shipped != printed) {
    const std::string fresh = "divsd.toml.expected";
    std::ofstream(fresh, std::ios::binary) << printed;
    ADD_FAILURE() << "config/divsd.toml differs from printDaemonConfig(DaemonConfig{}); the "
                     "current text is in "
                  << fresh
                  << " (in the test's working directory): "
                     "copy it over config/divsd.toml if the change is meant";
  }
}

TEST(DaemonConfigFile, EveryShippedKeyHasACommentWithItsKind) {
  // GIVEN config/divsd.toml's lines
  std::istringstream lines(fileText(DIVSNAV_DEFAULT_CONFIG));
  std::string line;
  std::string previous;
  int keys = 0;
  while (std::getline(lines, line)) {
    // THEN every "key = value" line follows a comment line naming its kind (and range/unit)
    if (!line.empty() && line[0] != '#' && line[0] != '[') {
      ++keys;
      EXPECT_EQ(previous.rfind("# ", 0), 0U) << line;
      const bool kind = previous.find("integer") != std::string::npos ||
                        previous.find("real in [") != std::string::npos ||
                        previous.find("true or false") != std::string::npos ||
                        previous.find("one of ") != std::string::npos ||
                        previous.find("string") != std::string::npos;
      EXPECT_TRUE(kind) << previous << "\n" << line;
    }
    previous = line;
  }
  // AND there are as many keys as the config has fields (13 divs, 37 control, 9 camera, 8 can,
  // 6 button, 6 led, 7 loop, 5 safety, 2 routes, 8 start_check, 4 autostart, 8 log)
  EXPECT_EQ(keys, 13 + 37 + 9 + 8 + 6 + 6 + 7 + 5 + 2 + 8 + 4 + 8);
}

TEST(DaemonConfigPrint, DefaultsParseBackAsTheDefaults) {
  std::string error;
  const auto c = parse(printDaemonConfig(DaemonConfig{}), &error);
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_TRUE(*c == DaemonConfig{});
}

TEST(DaemonConfigPrint, NonDefaultValuesInEveryTableRoundTrip) {
  // GIVEN a valid configuration with non-default values in every table
  const DaemonConfig changed = nonDefaults();
  ASSERT_EQ(validate(changed), std::nullopt);
  ASSERT_FALSE(changed == DaemonConfig{});
  // WHEN it is printed and parsed back
  const std::string text = printDaemonConfig(changed);
  std::string error;
  const auto back = parse(text, &error);
  // THEN the same configuration comes back, and prints the same
  ASSERT_TRUE(back.has_value()) << error << "\n" << text;
  EXPECT_TRUE(*back == changed) << text;
  EXPECT_EQ(printDaemonConfig(*back), text);
}

TEST(DaemonConfigPrint, EveryFieldOfTheDaemonTablesIsPrinted) {
  // GIVEN the defaults and, for each daemon table, the defaults with that table replaced by
  // the non-default one
  const DaemonConfig changed = nonDefaults();
  const std::vector<std::function<void(DaemonConfig&)>> tables = {
      [&](DaemonConfig& c) { c.camera = changed.camera; },
      [&](DaemonConfig& c) { c.can = changed.can; },
      [&](DaemonConfig& c) { c.button = changed.button; },
      [&](DaemonConfig& c) { c.led = changed.led; },
      [&](DaemonConfig& c) { c.loop = changed.loop; },
      [&](DaemonConfig& c) { c.safety = changed.safety; },
      [&](DaemonConfig& c) { c.routes = changed.routes; },
      [&](DaemonConfig& c) { c.start_check = changed.start_check; },
      [&](DaemonConfig& c) { c.autostart = changed.autostart; },
      [&](DaemonConfig& c) { c.log = changed.log; },
  };
  for (std::size_t i = 0; i < tables.size(); ++i) {
    DaemonConfig c;
    tables[i](c);
    c.led.enabled = false;  // alone the LED may not be on the default button's line
    // THEN each is unequal to the defaults and round-trips on its own
    EXPECT_FALSE(c == DaemonConfig{}) << i;
    std::string error;
    const auto back = parse(printDaemonConfig(c), &error);
    ASSERT_TRUE(back.has_value()) << i << ": " << error;
    EXPECT_TRUE(*back == c) << i;
  }
}

/// A valid value of a method parameter other than \a value (within its descriptor's range).
template <typename T>
T otherValue(const core::ParamInfo& info, T value) {
  if constexpr (std::is_enum_v<T>) {
    return static_cast<T>((static_cast<std::size_t>(value) + 1) % info.spellings.size());
  } else if constexpr (std::is_same_v<T, bool>) {
    return !value;
  } else if constexpr (std::is_same_v<T, int>) {
    return value < info.max ? value + 1 : value - 1;
  } else {
    return value < info.max ? value + (info.max - value) / 7.0 : value - (value - info.min) / 7.0;
  }
}

TEST(DaemonConfigPrint, EveryMethodParameterRoundTripsThroughItsTable) {
  // GIVEN, for each parameter of [divs] and [control] (the camera mount included), the
  // defaults with that one parameter changed
  const auto check = [](auto&& for_each_of) {
    int count = 0;
    for (int index = 0;; ++index) {
      DaemonConfig c;
      int i = 0;
      bool changed = false;
      std::string name;
      for_each_of(c, [&](const core::ParamInfo& info, auto& value) {
        if (i++ == index) {
          value = otherValue(info, value);
          changed = true;
          name = info.name;
        }
      });
      if (!changed) {
        return count;
      }
      ++count;
      // (each change alone keeps the configuration valid)
      EXPECT_EQ(validate(c), std::nullopt) << name;
      // WHEN printed and parsed back THEN it is the same configuration
      std::string error;
      const auto back = parse(printDaemonConfig(c), &error);
      EXPECT_TRUE(back.has_value()) << name << ": " << error;
      EXPECT_TRUE(back && *back == c) << name;
      EXPECT_FALSE(back && *back == DaemonConfig{}) << name;
    }
  };
  EXPECT_EQ(check([](DaemonConfig& c, auto&& visit) { core::forEachParam(c.divs, visit); }), 13);
  EXPECT_EQ(check([](DaemonConfig& c, auto&& visit) { nav::forEachNavParam(c.nav, visit); }), 41);
}

TEST(DaemonConfigPrint, ScenarioMethodTablesCopyIntoTheDaemonConfig) {
  // GIVEN [divs] and [control] tables as a divs-sim scenario writes them
  const std::string text =
      "[control]\nmode = \"continuous\"\nground_bins = 0\nlow_confidence_distance = 2.0\n"
      "[divs]\nw = 25\nd = 50\ne = 5\nselection = \"argmax\"\n"
      "[camera]\nhfov_deg = 70.0\nmount_height_m = 0.4\n";
  std::string error;
  const auto c = parse(text, &error);
  // THEN the daemon reads them into the same parameters
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_EQ(c->nav.mode, nav::ControlMode::kContinuous);
  EXPECT_EQ(c->nav.ground.bins, 0);
  EXPECT_EQ(c->nav.low_confidence_distance_m, 2.0);
  EXPECT_EQ(c->divs.selection, core::ShiftSelection::kArgmax);
  EXPECT_EQ(c->nav.ground.camera_hfov_deg, 70.0);
  EXPECT_EQ(c->nav.ground.camera_height_m, 0.4);
}

TEST(DaemonConfigParse, EmptyTextIsTheDefaults) {
  const auto c = parse("");
  ASSERT_TRUE(c.has_value());
  EXPECT_TRUE(*c == DaemonConfig{});
}

TEST(DaemonConfigParse, GpioLineByOffsetOrByName) {
  auto c = parse("[button]\nline = 5\n[led]\nenabled = true\nline = \"status_led\"\n");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->button.line.offset, 5);
  EXPECT_EQ(c->button.line.name, "");
  EXPECT_EQ(c->led.line.name, "status_led");
  EXPECT_NE(errorOf("[button]\nline = \"\"\n").find("t.toml:2: button.line must be"),
            std::string::npos);
  EXPECT_NE(errorOf("[button]\nline = 1024\n").find("t.toml:2: button.line must be"),
            std::string::npos);
  EXPECT_NE(errorOf("[button]\nline = 1.5\n").find("t.toml:2: button.line must be"),
            std::string::npos);
}

// ---- bad configs: the exact "file:LINE:" of the offending key -------------------------------

struct BadConfig {
  const char* file;
  int line;
  const char* message;  ///< the whole message after "FILE:LINE: " ("": toml++'s own wording)
};

class DaemonConfigBadFile : public testing::TestWithParam<BadConfig> {};

TEST_P(DaemonConfigBadFile, IsRefusedAtTheOffendingLine) {
  // GIVEN a bad configuration file
  const BadConfig& bad = GetParam();
  const std::string path = std::string(DIVSNAV_BAD_CONFIGS_DIR) + "/" + bad.file;
  config::Diagnostics diagnostics(path);
  // WHEN it is loaded
  const auto c = loadDaemonConfig(diagnostics);
  // THEN it is refused with one line: "FILE:LINE: message"
  ASSERT_FALSE(c.has_value());
  ASSERT_TRUE(diagnostics.error().has_value());
  const std::string& error = diagnostics.error()->message;
  const std::string prefix = path + ":" + std::to_string(bad.line) + ": ";
  EXPECT_EQ(error.rfind(prefix, 0), 0U) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  if (bad.message[0] != '\0') {
    EXPECT_EQ(error, prefix + bad.message);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, DaemonConfigBadFile,
    testing::Values(
        BadConfig{"unknown_key.toml", 4, "unknown key button.debounce"},
        BadConfig{"unknown_table.toml", 5, "unknown table [camra]"},
        BadConfig{"wrong_type.toml", 4, "loop.rate_hz must be an integer"},
        BadConfig{"bool_as_integer.toml", 3, "loop.realtime must be true or false"},
        BadConfig{"out_of_range.toml", 4, "can.node_id = 64 is outside [0, 63]"},
        BadConfig{"bad_enum.toml", 4, "safety.recovery must be auto or command"},
        BadConfig{"bad_route_name.toml", 4,
                  "autostart.route: a route name has only letters, digits, '-' and '_'"},
        BadConfig{"syntax_error.toml", 4, ""},
        BadConfig{"top_level_key.toml", 2, "unknown key rate_hz (every key belongs to a table)"},
        BadConfig{"control_camera_key.toml", 4,
                  "control.camera_hfov is set in [camera] (as hfov_deg)"},
        BadConfig{"long_press_not_above_debounce.toml", 4,
                  "button.long_press_ms = 150 must be longer than button.debounce_ms = 200"},
        BadConfig{"e_not_below_d.toml", 4,
                  "divs.e = 10 must be smaller than divs.d = 10 (WINC needs at least one window "
                  "start, eq. 9)"},
        BadConfig{"frame_narrower_than_bins.toml", 7,
                  "camera.width x camera.height = 32x480 does not suit [divs]: image width 32 "
                  "with downscale 1 leaves 32 columns, fewer than divs.d = 50 bins"},
        BadConfig{"bad_gpio_line.toml", 3,
                  "button.line must be a line offset in [0, 1023] or a non-empty line name"},
        BadConfig{"deadman_shorter_than_two_periods.toml", 6,
                  "can.command_timeout_ms = 80 is shorter than two command periods (2 x 1000 / "
                  "loop.rate_hz = 100 ms): the firmware's deadman would stop the wheels between "
                  "set-points"}),
    [](const testing::TestParamInfo<BadConfig>& test) {
      std::string name = test.param.file;
      name = name.substr(0, name.find('.'));
      return name;
    });

TEST(DaemonConfigParse, RouteNameErrorNamesTheKeyAndTheRule) {
  const std::string error = errorOf("[autostart]\nroute = \"a/b\"\n");
  EXPECT_EQ(error.rfind("t.toml:2: autostart.route: ", 0), 0U) << error;
  EXPECT_TRUE(parse("[autostart]\nroute = \"latest\"\n").has_value());
  EXPECT_TRUE(parse("[autostart]\nroute = \"Corridor-2_b\"\n").has_value());
  EXPECT_NE(errorOf("[autostart]\nroute = \"\"\n").find("t.toml:2: autostart.route"),
            std::string::npos);
  EXPECT_NE(errorOf("[autostart]\nroute = \"x.divsroute\"\n").find("t.toml:2: autostart.route"),
            std::string::npos);
}

TEST(DaemonConfigParse, CrossFieldRulesPointAtTheFirstKeyPresent) {
  struct Case {
    const char* text;
    const char* prefix;
  };
  for (const Case& c : {
           // divs.d alone: camera.width and .height are absent, divs.d is the next key named
           Case{"[divs]\nw = 3\nd = 700\n", "t.toml:3: camera.width x camera.height = 640x480"},
           Case{"[divs]\ne = 20\n[control]\nground_bins = 12\n", "t.toml:4: control.ground_bins"},
           Case{"[led]\nfast_blink_hz = 1.0\n", "t.toml:2: led.fast_blink_hz = 1 must be above"},
           Case{"[led]\nenabled = true\nline = 0\n", "t.toml:3: led.line is the button's line"},
           Case{"[button]\nline = \"b\"\n[led]\nenabled = true\nline = \"b\"\n",
                "t.toml:5: led.line is the button's line"},
           Case{"[camera]\nfps = 5\n", "t.toml:2: safety.camera_stale_ms = 300 is shorter"},
           Case{"[safety]\nzero_command_deadline_ms = 10\n",
                "t.toml:2: safety.zero_command_deadline_ms = 10 is shorter"},
           Case{"[routes]\nmax_route_length_m = 10000\n[divs]\nq = 0.001\n",
                "t.toml:2: routes.max_route_length_m / divs.q"},
           Case{"[routes]\nmax_route_length_m = 1.0\ncheckpoint_m = 2.0\n",
                "t.toml:3: routes.checkpoint_m = 2 exceeds"},
           Case{"[autostart]\nenabled = true\nwait_for_button = true\n[button]\nenabled = false\n",
                "t.toml:3: autostart.wait_for_button needs button.enabled"},
           Case{"[can]\ninterface = \"a_very_long_name0\"\n", "t.toml:2: can.interface"},
           Case{"[can]\ninterface = \"\"\n", "t.toml:2: can.interface"},
           Case{"[camera]\ndevice = \"\"\n", "t.toml:2: camera.device must not be empty"},
           Case{"[button]\nchip = \"\"\n", "t.toml:2: button.chip must not be empty"},
           Case{"[control]\nmode = \"continuous\"\nstabilize = false\ncorrection_turn_rate = 0.2\n",
                "t.toml:1: control.correction_turn_rate must be below"},
           Case{"[start_check]\nmax_heading = 35.0\n",
                "t.toml:2: start_check.search must be at least start_check.max_heading"},
           Case{"[camera]\nhfov_deg = 40.0\n",
                "t.toml:2: start_check.search = 30.0 deg exceeds half the camera's field of view "
                "(20.0 deg)"},
       }) {
    const std::string error = errorOf(c.text);
    EXPECT_EQ(error.rfind(c.prefix, 0), 0U) << c.text << "\n→ " << error;
  }
}

TEST(DaemonConfigParse, NonTableTopLevelAndTableTypedKeysAreRefused) {
  EXPECT_EQ(errorOf("camera = 5\n"), "t.toml:1: camera must be a table ([camera])");
  EXPECT_EQ(errorOf("[button]\nchip = 3\n"), "t.toml:2: button.chip must be a string");
  EXPECT_EQ(errorOf("[loop]\nrate_hz = 5\n"), "t.toml:2: loop.rate_hz = 5 is outside [10, 500]");
  EXPECT_EQ(errorOf("[camera]\npixel_format = \"NV12\"\n"),
            "t.toml:2: camera.pixel_format must be auto, GREY, YUYV or MJPG");
  EXPECT_EQ(errorOf("[log]\nlevel = \"verbose\"\n"),
            "t.toml:2: log.level must be trace, debug, info, warn or error");
  EXPECT_EQ(errorOf("[routes]\ncheckpoint_m = nan\n"),
            "t.toml:2: routes.checkpoint_m = nan is outside [0.1, 100]");
}

TEST(DaemonConfigLoad, MissingFileIsOneClearError) {
  config::Diagnostics diagnostics("/nonexistent/divsd.toml");
  EXPECT_FALSE(loadDaemonConfig(diagnostics).has_value());
  ASSERT_TRUE(diagnostics.error().has_value());
  EXPECT_EQ(diagnostics.error()->message, "/nonexistent/divsd.toml: cannot open the file");
}

TEST(DaemonConfigLoad, DirectoryIsOneClearError) {
  config::Diagnostics diagnostics(DIVSNAV_BAD_CONFIGS_DIR);
  EXPECT_FALSE(loadDaemonConfig(diagnostics).has_value());
  ASSERT_TRUE(diagnostics.error().has_value());
  EXPECT_EQ(diagnostics.error()->message,
            std::string(DIVSNAV_BAD_CONFIGS_DIR) + ": is a directory, not a configuration file");
}

TEST(DaemonConfigParse, SyntaxErrorsStayOnOneLine) {
  // GIVEN a syntax error whose character toml++ quotes is a line break
  const std::string error = errorOf("[led]\nenabled = tr\nue\n");
  // THEN the message is still one line, at the error's line
  EXPECT_EQ(error.rfind("t.toml:2: ", 0), 0U) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

// ---- validate() on configurations built in code ---------------------------------------------

TEST(DaemonConfigValidate, DefaultsAreValid) {
  EXPECT_EQ(validate(DaemonConfig{}), std::nullopt);
}

TEST(DaemonConfigValidate, RangesAndEnumsAreCheckedWithoutAFile) {
  DaemonConfig c;
  c.loop.command_priority = 0;
  EXPECT_EQ(validate(c), "loop.command_priority = 0 is outside [1, 99]");
  c = {};
  c.routes.checkpoint_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(c), std::nullopt);
  c = {};
  c.safety.recovery = static_cast<RecoveryMode>(7);
  EXPECT_EQ(validate(c), "safety.recovery has an unknown value");
  c = {};
  c.button.line.offset = 5000;
  EXPECT_EQ(validate(c), "button.line = 5000 is outside [0, 1023]");
  c = {};
  c.nav.ground.camera_hfov_deg = 200.0;
  EXPECT_EQ(validate(c), "camera.hfov_deg = 200 is outside [1, 170]");
  c = {};
  c.divs.selection_distance_m = 0.0;
  EXPECT_NE(validate(c), std::nullopt);
}

TEST(DaemonConfigValidate, RouteCapacityFollowsLengthAndQ) {
  DaemonConfig c;
  EXPECT_EQ(routeCapacityFrames(c), 33335U);  // ⌈500 / 0.015⌉ + 1
  c.routes.max_route_length_m = 1.0;
  c.divs.selection_distance_m = 0.5;
  EXPECT_EQ(routeCapacityFrames(c), 3U);
}

// ---- conversions for the hardware layer -----------------------------------------------------

TEST(DaemonConfigConvert, HardwareSettingsCarryTheConfiguredValues) {
  const DaemonConfig c = nonDefaults();
  const hw::V4l2CameraConfig v4l2 = v4l2CameraConfig(c.camera);
  EXPECT_EQ(v4l2.device, c.camera.device);
  EXPECT_EQ(v4l2.width, 320);
  EXPECT_EQ(v4l2.height, 240);
  EXPECT_EQ(v4l2.fps, 60);
  ASSERT_EQ(v4l2.formats.size(), 1U);
  EXPECT_EQ(v4l2.formats[0], hw::PixelFormat::kMjpeg);
  EXPECT_EQ(v4l2CameraConfig(CameraConfig{}).formats.size(), 3U);

  const hw::MotorControllerConfig mc = motorControllerConfig(c.can);
  EXPECT_EQ(mc.node_id, 7);
  EXPECT_EQ(mc.heartbeat_timeout_ns, 500'000'000);
  EXPECT_EQ(mc.encoder_timeout_ns, 40'000'000);

  const hw::DebounceConfig debounce = debounceConfig(c.button);
  EXPECT_EQ(debounce.settle_ns, 30'000'000);
  EXPECT_EQ(debounce.long_press_ns, 1'500'000'000);

  EXPECT_EQ(c.loop.period_ns(), 10'000'000);
  EXPECT_EQ(toString(LogLevel::kWarn), "warn");
  EXPECT_EQ(toString(RecoveryMode::kCommand), "command");
  EXPECT_EQ(toString(CameraFormat::kYuyv), "YUYV");
}

}  // namespace
}  // namespace divsnav::daemon
