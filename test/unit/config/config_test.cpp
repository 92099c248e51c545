// loadConfig(): every error path names the key, the value and what is allowed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/config/schema.hpp"
#include "core/config/text.hpp"

namespace gatsbi::config {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::SizeIs;

std::vector<std::string> lines(const LoadResult& r) {
  std::vector<std::string> out;
  for (const Problem& p : r.problems) out.push_back(formatProblem("t.toml", p));
  return out;
}

std::vector<std::string> problems(const std::string& text) { return lines(loadConfig(text, "t.toml")); }

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- valid inputs ------------------------------------------------------------------------------

TEST(LoadConfig, EmptyTextGivesTheSchemaDefaults) {
  const LoadResult r = loadConfig("", "empty.toml");
  EXPECT_TRUE(r.ok()) << formatProblems("empty.toml", r.problems);
  EXPECT_EQ(r.params, Params{});
  EXPECT_EQ(r.params.exec.base_rate_hz, 100u);
  EXPECT_EQ(r.params.exec.frame_margin_pct, 20u);
  EXPECT_EQ(r.params.exec.schedule_file, "schedule.toml");
  EXPECT_EQ(r.params.exec.memory_budget_mib, 2048u);
  EXPECT_EQ(r.params.exec.map_share_mib, 1024u);
  EXPECT_EQ(r.params.log.dir, "log");
  EXPECT_EQ(r.params.log.flush_rate_hz, 10u);
  EXPECT_EQ(r.params.lidar.udp_port, 2368);
  EXPECT_EQ(r.params.lidar.position_port, 8308);
  EXPECT_EQ(r.params.lidar.sensor_address, "192.168.1.201");
  EXPECT_EQ(r.params.lidar.bind_address, "0.0.0.0");
  EXPECT_DOUBLE_EQ(r.params.lidar.max_range_m, 100.0);
  EXPECT_EQ(r.params.lidar.return_mode, ReturnMode::kStrongest);
  EXPECT_EQ(r.params.mavlink.device, "/dev/ttyTHS1");
  EXPECT_EQ(r.params.mavlink.baud, 921600u);
  EXPECT_EQ(r.params.mavlink.autopilot, Autopilot::kPx4);
  EXPECT_EQ(r.params.mavlink.system_id, 1);
  EXPECT_EQ(r.params.mavlink.component_id, 191);
  EXPECT_DOUBLE_EQ(r.params.mavlink.heartbeat_timeout_s, 1.5);
  EXPECT_FALSE(r.params.mavlink.signing);
  EXPECT_EQ(r.params.mavlink.camera_trigger, CameraTrigger::kImageStartCapture);
  EXPECT_EQ(r.params.mavlink.setpoint_rate_hz, 20u);
  EXPECT_DOUBLE_EQ(r.params.view.cone_deg, 20.0);
  EXPECT_DOUBLE_EQ(r.params.view.min_m, 2.0);
  EXPECT_DOUBLE_EQ(r.params.view.max_m, 5.0);
  EXPECT_DOUBLE_EQ(r.params.view.half_fov_deg, 30.0);
  EXPECT_EQ(r.params.camera.image_width_px, 544u);
  EXPECT_EQ(r.params.camera.image_height_px, 384u);
  EXPECT_DOUBLE_EQ(r.params.map.resolution_m, 1.0);
  EXPECT_DOUBLE_EQ(r.params.planner.dd, 1.25);
  EXPECT_THAT(r.params.mission.waypoints, IsEmpty());
  EXPECT_TRUE(r.params.mission.home_return);
}

TEST(LoadConfig, CommentsAndEmptySectionsAreValid) {
  const LoadResult r = loadConfig("# nothing here\n\n[view]\n# still nothing\n[sitl]\n", "c.toml");
  EXPECT_TRUE(r.ok()) << formatProblems("c.toml", r.problems);
  EXPECT_EQ(r.params, Params{});
}

TEST(LoadConfig, ValuesReachTheirFields) {
  const LoadResult r = loadConfig(R"(
[view]
cone_deg = 0          # the paper's hardware runs used a 0 degree cone
min_m = 8
max_m = 10.5
[lidar]
return_mode = "dual"
sensor_address = "10.0.0.7"
[mavlink]
baud = 57600
autopilot = "ardupilot"
camera_trigger = "digicam_control"
signing = true
signing_key_file = "keys/link.key"
[camera]
mount = "gimbal"
[planner]
seed = 9223372036854775807
[mission]
waypoints = [[0, 0, 3], [5.5, -2, 3.25]]
home_return = false
)",
                                  "v.toml");
  ASSERT_TRUE(r.ok()) << formatProblems("v.toml", r.problems);
  EXPECT_DOUBLE_EQ(r.params.view.cone_deg, 0.0);
  EXPECT_DOUBLE_EQ(r.params.view.min_m, 8.0);
  EXPECT_DOUBLE_EQ(r.params.view.max_m, 10.5);
  EXPECT_EQ(r.params.lidar.return_mode, ReturnMode::kDual);
  EXPECT_EQ(r.params.lidar.sensor_address, "10.0.0.7");
  EXPECT_EQ(r.params.mavlink.baud, 57600u);
  EXPECT_EQ(r.params.mavlink.autopilot, Autopilot::kArdupilot);
  EXPECT_EQ(r.params.mavlink.camera_trigger, CameraTrigger::kDigicamControl);
  EXPECT_TRUE(r.params.mavlink.signing);
  EXPECT_EQ(r.params.mavlink.signing_key_file, "keys/link.key");
  EXPECT_EQ(r.params.camera.mount, CameraMount::kGimbal);
  EXPECT_EQ(r.params.planner.seed, 9223372036854775807ULL);
  EXPECT_THAT(r.params.mission.waypoints, ElementsAre(Vec3{0, 0, 3}, Vec3{5.5, -2, 3.25}));
  EXPECT_FALSE(r.params.mission.home_return);
  // Untouched keys keep their defaults.
  EXPECT_DOUBLE_EQ(r.params.view.half_fov_deg, 30.0);
}

TEST(LoadConfig, DottedKeysAtTheRootAreTheSameAsSections) {
  const LoadResult r = loadConfig("view.cone_deg = 15\nplanner.dd = 2.5\n", "d.toml");
  ASSERT_TRUE(r.ok()) << formatProblems("d.toml", r.problems);
  EXPECT_DOUBLE_EQ(r.params.view.cone_deg, 15.0);
  EXPECT_DOUBLE_EQ(r.params.planner.dd, 2.5);
}

TEST(LoadConfig, ShippedConfigurationsAreValid) {
  for (const char* name : {"config/companion.toml", "config/sitl.toml"}) {
    const std::string path = std::string(GATSBI_SOURCE_DIR) + "/" + name;
    const std::string text = readFile(path);
    ASSERT_FALSE(text.empty()) << path;
    const LoadResult r = loadConfig(text, name);
    EXPECT_TRUE(r.ok()) << formatProblems(name, r.problems);
  }
}

TEST(LoadConfig, ShippedFlightConfigurationUsesThePapersParameters) {
  const LoadResult r = loadConfig(readFile(std::string(GATSBI_SOURCE_DIR) + "/config/companion.toml"),
                                  "companion.toml");
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.params.view.cone_deg, 20.0);
  EXPECT_DOUBLE_EQ(r.params.view.min_m, 2.0);
  EXPECT_DOUBLE_EQ(r.params.view.max_m, 5.0);
  EXPECT_DOUBLE_EQ(r.params.planner.dd, 1.25);
}

// Each row's binding writes exactly its own field: setting one key away from its default changes
// that key's read-back and no other.
TEST(Schema, EveryRowWritesOnlyItsOwnField) {
  const auto schema = parameterSchema();
  ASSERT_THAT(schema, SizeIs(::testing::Gt(40u)));
  const Params defaults;
  for (const auto& s : schema) {
    Value v = defaultValue(s);
    switch (s.rule.type) {
      case ValueType::kBool: v = !s.def.flag; break;
      case ValueType::kInt:
        v = s.rule.int_choices.empty() ? (s.def.integer == s.rule.int_max ? s.rule.int_min : s.rule.int_max)
                                       : s.rule.int_choices.front();
        break;
      case ValueType::kFloat: v = s.def.real == s.rule.max ? s.rule.min : s.rule.max; break;
      case ValueType::kString:
        v = std::string(s.rule.format == TextFormat::kIpv4 ? "10.1.2.3" : "changed");
        break;
      case ValueType::kEnum: v = std::int64_t{1}; break;
      case ValueType::kVec3List: v = std::vector<Vec3>{{1, 2, 3}}; break;
    }
    Params p;
    s.bind.assign(p, v);
    EXPECT_EQ(s.bind.read(p), v) << s.key;
    int changed = 0;
    for (const auto& other : schema) changed += other.bind.read(p) != other.bind.read(defaults) ? 1 : 0;
    EXPECT_EQ(changed, 1) << s.key;

    // And the same value written as TOML reaches the same field.
    const std::string section(s.key.substr(0, s.key.find('.')));
    const std::string member(s.key.substr(s.key.find('.') + 1));
    const std::string toml = "[" + section + "]\n" + member + " = " + text::tomlLiteral(v, s.rule) + "\n";
    const LoadResult r = loadConfig(toml, "one.toml");
    EXPECT_EQ(s.bind.read(r.params), v) << s.key << "\n" << toml << formatProblems("one.toml", r.problems);
  }
}

TEST(Schema, KeysAreSectionDotName) {
  for (const auto& s : parameterSchema()) {
    const auto dot = s.key.find('.');
    ASSERT_NE(dot, std::string_view::npos) << s.key;
    EXPECT_EQ(s.key.find('.', dot + 1), std::string_view::npos) << s.key;
    EXPECT_EQ(findParameter(s.key), &s);
  }
  EXPECT_EQ(findParameter("view.nope"), nullptr);
}

TEST(RenderConfigToml, RoundTripsEveryValueExactly) {
  Params p;
  p.view.cone_deg = 0.1;
  p.view.max_m = 7.123456789012345;
  p.planner.dd = 1.0000000000000002;
  p.log.dir = "runs/with \"quotes\" and \\ backslash\ttab and caf\xc3\xa9";
  p.mavlink.signing = true;
  p.mavlink.signing_key_file = "/etc/gatsbi/key";
  p.lidar.return_mode = ReturnMode::kLast;
  p.mission.waypoints = {{0.5, -1e-3, 3}, {-9999.5, 10000, 1e-300}};
  p.planner.seed = 123456789012345ULL;
  const std::string text = renderConfigToml(p);
  const LoadResult r = loadConfig(text, "rendered.toml");
  ASSERT_TRUE(r.ok()) << formatProblems("rendered.toml", r.problems) << text;
  EXPECT_EQ(r.params, p);
}

// ---- wrong types -------------------------------------------------------------------------------

TEST(LoadConfig, WrongTypeNamesKeyValueTypeAndRange) {
  EXPECT_THAT(problems("[exec]\nbase_rate_hz = \"fast\"\n"),
              ElementsAre("t.toml: exec.base_rate_hz: \"fast\" is a string, expected an integer in "
                          "[1, 1000] Hz"));
  EXPECT_THAT(problems("[view]\ncone_deg = true\n"),
              ElementsAre("t.toml: view.cone_deg: true is a boolean, expected a number in [0, 89] deg"));
  EXPECT_THAT(problems("[mavlink]\nsigning = 1\n"),
              ElementsAre("t.toml: mavlink.signing: 1 is an integer, expected true or false"));
  EXPECT_THAT(problems("[mavlink]\ndevice = 7\n"),
              ElementsAre(HasSubstr("t.toml: mavlink.device: 7 is an integer, expected a string")));
  EXPECT_THAT(problems("[lidar]\nreturn_mode = 2\n"),
              ElementsAre("t.toml: lidar.return_mode: 2 is an integer, expected a string, one of "
                          "strongest, last, dual"));
  EXPECT_THAT(problems("[mission]\nwaypoints = \"home\"\n"),
              ElementsAre(HasSubstr("t.toml: mission.waypoints: \"home\" is a string, expected an "
                                    "array of up to 256 [x, y, z] triples")));
  EXPECT_THAT(problems("[view]\nmax_m = [5]\n"),
              ElementsAre("t.toml: view.max_m: [5] is an array, expected a number in [0.5, 50] m"));
  EXPECT_THAT(problems("[view]\nmax_m = { a = 1 }\n"),
              ElementsAre("t.toml: view.max_m: {...} is a table, expected a number in [0.5, 50] m"));
  EXPECT_THAT(problems("[view]\nmax_m = 1979-05-27\n"),
              ElementsAre("t.toml: view.max_m: 1979-05-27 is a date, expected a number in [0.5, 50] m"));
  EXPECT_THAT(problems("[view]\nmax_m = 07:32:00\n"),
              ElementsAre("t.toml: view.max_m: 07:32:00 is a time, expected a number in [0.5, 50] m"));
}

TEST(LoadConfig, FloatIsNotAnInteger) {
  EXPECT_THAT(problems("[exec]\nbase_rate_hz = 100.0\n"),
              ElementsAre("t.toml: exec.base_rate_hz: 100.0 is a float, expected an integer in "
                          "[1, 1000] Hz"));
}

TEST(LoadConfig, IntegerIsAcceptedAsAFloat) {
  const LoadResult r = loadConfig("[view]\nmax_m = 6\n", "t.toml");
  EXPECT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.params.view.max_m, 6.0);
}

// ---- ranges ------------------------------------------------------------------------------------

TEST(LoadConfig, OutOfRangeLowAndHigh) {
  EXPECT_THAT(problems("[view]\ncone_deg = 95\n"),
              ElementsAre("t.toml: view.cone_deg: 95 is out of range [0, 89] deg"));
  EXPECT_THAT(problems("[view]\ncone_deg = -0.5\n"),
              ElementsAre("t.toml: view.cone_deg: -0.5 is out of range [0, 89] deg"));
  EXPECT_THAT(problems("[map]\nresolution_m = 0.05\n"),
              ElementsAre("t.toml: map.resolution_m: 0.05 is out of range [0.1, 2] m"));
  EXPECT_THAT(problems("[map]\nresolution_m = 2.5\n"),
              ElementsAre("t.toml: map.resolution_m: 2.5 is out of range [0.1, 2] m"));
  EXPECT_THAT(problems("[planner]\ndd = 0.99\n"),
              ElementsAre("t.toml: planner.dd: 0.99 is out of range [1, 10] ratio"));
  EXPECT_THAT(problems("[exec]\nbase_rate_hz = 0\n"),
              ElementsAre("t.toml: exec.base_rate_hz: 0 is out of range [1, 1000] Hz"));
  EXPECT_THAT(problems("[exec]\nbase_rate_hz = 1001\n"),
              ElementsAre("t.toml: exec.base_rate_hz: 1001 is out of range [1, 1000] Hz"));
  EXPECT_THAT(problems("[mavlink]\nsetpoint_rate_hz = 9\n"),
              ElementsAre("t.toml: mavlink.setpoint_rate_hz: 9 is out of range [10, 100] Hz"));
  EXPECT_THAT(problems("[lidar]\nudp_port = 65536\n"),
              ElementsAre("t.toml: lidar.udp_port: 65536 is out of range [1, 65535]"));
  EXPECT_THAT(problems("[planner]\nseed = -1\n"),
              ElementsAre("t.toml: planner.seed: -1 is out of range [0, 9223372036854775807]"));
}

TEST(LoadConfig, RangeEndsAreInside) {
  EXPECT_TRUE(loadConfig("[view]\ncone_deg = 89\nhalf_fov_deg = 1\n", "t").ok());
  EXPECT_TRUE(loadConfig("[map]\nresolution_m = 0.1\n", "t").ok());
  EXPECT_TRUE(loadConfig("[map]\nresolution_m = 2\n", "t").ok());
  EXPECT_TRUE(loadConfig("[planner]\ndd = 1.0\n", "t").ok());
}

TEST(LoadConfig, NanAndInfinityAreOutOfRange) {
  EXPECT_THAT(problems("[view]\ncone_deg = nan\n"),
              ElementsAre("t.toml: view.cone_deg: nan is out of range [0, 89] deg"));
  EXPECT_THAT(problems("[view]\nmax_m = inf\n"),
              ElementsAre("t.toml: view.max_m: inf is out of range [0.5, 50] m"));
  EXPECT_THAT(problems("[view]\nmin_m = -inf\n"),
              ElementsAre("t.toml: view.min_m: -inf is out of range [0.5, 50] m"));
}

TEST(LoadConfig, BaudMustBeAStandardRate) {
  const auto p = problems("[mavlink]\nbaud = 100000\n");
  ASSERT_THAT(p, SizeIs(1));
  EXPECT_THAT(p[0], HasSubstr("t.toml: mavlink.baud: 100000 is not one of 9600, 19200,"));
  EXPECT_THAT(p[0], HasSubstr("921600"));
  EXPECT_THAT(p[0], HasSubstr(" Bd"));
  EXPECT_TRUE(loadConfig("[mavlink]\nbaud = 115200\n", "t").ok());
}

// ---- enums and strings -------------------------------------------------------------------------

TEST(LoadConfig, BadEnumNamesTheAllowedValues) {
  EXPECT_THAT(problems("[lidar]\nreturn_mode = \"first\"\n"),
              ElementsAre("t.toml: lidar.return_mode: \"first\" is not one of strongest, last, dual"));
  EXPECT_THAT(problems("[mavlink]\nautopilot = \"PX4\"\n"),
              ElementsAre("t.toml: mavlink.autopilot: \"PX4\" is not one of px4, ardupilot"));
  EXPECT_THAT(problems("[camera]\nmount = \"sideways\"\n"),
              ElementsAre("t.toml: camera.mount: \"sideways\" is not one of forward, gimbal, up, down"));
  EXPECT_THAT(problems("[mavlink]\ncamera_trigger = \"\"\n"),
              ElementsAre("t.toml: mavlink.camera_trigger: \"\" is not one of image_start_capture, "
                          "digicam_control"));
}

TEST(LoadConfig, Ipv4Addresses) {
  for (const char* good : {"0.0.0.0", "10.0.0.1", "192.168.1.201", "255.255.255.255"}) {
    EXPECT_TRUE(loadConfig(std::string("[lidar]\nsensor_address = \"") + good + "\"\n", "t").ok()) << good;
  }
  for (const char* bad : {"", "256.1.1.1", "1.2.3", "1.2.3.4.5", "01.2.3.4", "a.b.c.d", "1..2.3",
                          "1.2.3.4 ", " 1.2.3.4", "1.2.3.", "1234.1.1.1", "::1"}) {
    const auto p = problems(std::string("[lidar]\nbind_address = \"") + bad + "\"\n");
    ASSERT_THAT(p, SizeIs(1)) << bad;
    EXPECT_THAT(p[0], HasSubstr("t.toml: lidar.bind_address: \""));
    EXPECT_THAT(p[0], HasSubstr("is not valid, expected an IPv4 address a.b.c.d")) << bad;
  }
}

TEST(LoadConfig, RequiredTextMustNotBeEmpty) {
  EXPECT_THAT(problems("[log]\ndir = \"\"\n"),
              ElementsAre("t.toml: log.dir: \"\" is not valid, expected non-empty text up to 1024 bytes"));
  EXPECT_TRUE(loadConfig("[mavlink]\nsigning_key_file = \"\"\n", "t").ok());
}

TEST(LoadConfig, OverlongTextAndNulAreRejected) {
  EXPECT_THAT(problems("[log]\ndir = \"" + std::string(1025, 'a') + "\"\n"),
              ElementsAre(HasSubstr("is 1025 bytes long, at most 1024")));
  EXPECT_THAT(problems("[log]\ndir = \"a\\u0000b\"\n"),
              ElementsAre("t.toml: log.dir: \"a\\u0000b\" contains a NUL character"));
}

// ---- vec3 lists --------------------------------------------------------------------------------

TEST(LoadConfig, BadWaypointsNameTheElement) {
  EXPECT_THAT(problems("[mission]\nwaypoints = [[1, 2, 3], [1, 2], [1, 2, 3, 4], 5]\n"),
              ElementsAre("t.toml: mission.waypoints[1]: [1, 2] has 2 elements, expected [x, y, z] "
                          "with each in [-10000, 10000] m",
                          "t.toml: mission.waypoints[2]: [1, 2, 3, 4] has 4 elements, expected "
                          "[x, y, z] with each in [-10000, 10000] m",
                          "t.toml: mission.waypoints[3]: 5 is an integer, expected [x, y, z] with "
                          "each in [-10000, 10000] m"));
  EXPECT_THAT(problems("[mission]\nwaypoints = [[1, \"a\", 3]]\n"),
              ElementsAre("t.toml: mission.waypoints[0][1]: \"a\" is a string, expected a finite "
                          "number in [-10000, 10000] m"));
  EXPECT_THAT(problems("[mission]\nwaypoints = [[1, 2, nan]]\n"),
              ElementsAre("t.toml: mission.waypoints[0][2]: nan is not finite, expected a number in "
                          "[-10000, 10000] m"));
  EXPECT_THAT(problems("[mission]\nwaypoints = [[inf, 2, 3]]\n"),
              ElementsAre(HasSubstr("mission.waypoints[0][0]: inf is not finite")));
  EXPECT_THAT(problems("[mission]\nwaypoints = [[0, 0, 10000.5]]\n"),
              ElementsAre("t.toml: mission.waypoints[0][2]: 10000.5 is out of range [-10000, 10000] m"));
  EXPECT_THAT(problems("[mission]\nwaypoints = [[[1], 2, 3]]\n"),
              ElementsAre(HasSubstr("mission.waypoints[0][0]: [1] is an array, expected a finite number")));
}

TEST(LoadConfig, TooManyWaypoints) {
  std::string list;
  for (std::size_t i = 0; i <= kMaxWaypoints; ++i) list += (i ? ", " : "") + std::string("[0, 0, 1]");
  EXPECT_THAT(problems("[mission]\nwaypoints = [" + list + "]\n"),
              ElementsAre("t.toml: mission.waypoints: has 257 entries, at most 256"));
}

// ---- unknown keys and sections -----------------------------------------------------------------

TEST(LoadConfig, UnknownKeyIsRejectedWithTheSectionsKeys) {
  EXPECT_THAT(problems("[view]\ncone = 20\n"),
              ElementsAre("t.toml: view.cone: unknown key (did you mean view.cone_deg?); [view] has "
                          "cone_deg, min_m, max_m, half_fov_deg"));
  EXPECT_THAT(problems("[view]\nresolution_m = 1\n"),
              ElementsAre(HasSubstr("t.toml: view.resolution_m: unknown key (did you mean "
                                    "map.resolution_m?)")));
  EXPECT_THAT(problems("[view]\nzzzzzz = 1\n"),
              ElementsAre("t.toml: view.zzzzzz: unknown key; [view] has cone_deg, min_m, max_m, "
                          "half_fov_deg"));
}

TEST(LoadConfig, UnknownSectionIsRejected) {
  EXPECT_THAT(problems("[veiw]\ncone_deg = 20\n"),
              ElementsAre("t.toml: veiw: unknown section (did you mean view?); the sections are exec, "
                          "log, lidar, mavlink, view, camera, map, planner, vehicle, mission, detector, sitl"));
  EXPECT_THAT(problems("[view.extra]\na = 1\n"),
              ElementsAre(HasSubstr("t.toml: view.extra: unknown key; [view] has")));
  EXPECT_THAT(problems("[[view]]\ncone_deg = 1\n"),
              ElementsAre(HasSubstr("t.toml: view: [{...}] is an array, expected the table [view]")));
}

TEST(LoadConfig, KeyOutsideAnySectionIsRejected) {
  EXPECT_THAT(problems("cone_deg = 20\n"),
              ElementsAre(HasSubstr("t.toml: cone_deg: unknown key (did you mean view.cone_deg?); the "
                                    "sections are exec,")));
  EXPECT_THAT(problems("view = 3\n"),
              ElementsAre("t.toml: view: 3 is an integer, expected the table [view]"));
}

TEST(LoadConfig, StrangeKeysStayOnOneLine) {
  const auto p = problems("[view]\n\"a\\nb\\u0001\" = 1\n");
  ASSERT_THAT(p, SizeIs(1));
  EXPECT_EQ(p[0].find('\n'), std::string::npos);
  EXPECT_THAT(p[0], HasSubstr("view.a\\x0ab\\x01: unknown key"));
}

// ---- cross-field rules -------------------------------------------------------------------------

TEST(LoadConfig, CrossFieldRulesNameBothKeys) {
  EXPECT_THAT(problems("[exec]\nmemory_budget_mib = 1024\nmap_share_mib = 1024\n"),
              ElementsAre("t.toml: exec.map_share_mib: 1024 MiB must be less than "
                          "exec.memory_budget_mib (1024 MiB)"));
  EXPECT_THAT(problems("[view]\nmin_m = 6\n"),
              ElementsAre("t.toml: view.min_m: 6 m must be less than view.max_m (5 m)"));
  EXPECT_THAT(problems("[view]\nmin_m = 5\n"),
              ElementsAre("t.toml: view.min_m: 5 m must be less than view.max_m (5 m)"));
  EXPECT_THAT(problems("[mavlink]\nsigning = true\n"),
              ElementsAre("t.toml: mavlink.signing_key_file: must be set when mavlink.signing is true"));
  EXPECT_THAT(problems("[lidar]\nudp_port = 8308\n"),
              ElementsAre("t.toml: lidar.position_port: 8308 must differ from lidar.udp_port (8308)"));
  EXPECT_THAT(problems("[lidar]\nmax_range_m = 20\n"),
              ElementsAre("t.toml: map.max_range_m: 30 m must be at most lidar.max_range_m (20 m)"));
  EXPECT_THAT(problems("[camera]\npitch_deg = 45\n"),
              ElementsAre("t.toml: camera.pitch_deg: 45 deg must be at most camera.pitch_max_deg (30 deg)"));
  EXPECT_THAT(problems("[camera]\npitch_min_deg = 10\n"),
              ElementsAre("t.toml: camera.pitch_min_deg: 10 deg must be at most camera.pitch_deg (0 deg)"));
  EXPECT_THAT(problems("[exec]\nbase_rate_hz = 50\n[log]\nflush_rate_hz = 100\n"),
              ElementsAre("t.toml: log.flush_rate_hz: 100 Hz must be at most exec.base_rate_hz (50 Hz)"));
  EXPECT_THAT(problems("[vehicle]\nreach_margin_m = 0.6\n"),
              ElementsAre("t.toml: vehicle.reach_margin_m: 0.6 m must be at most vehicle.safety_margin_m (0.5 m)"));
  EXPECT_THAT(problems("[map]\ntree_reserve_mib = 1500\n"),
              ElementsAre("t.toml: map.tree_reserve_mib: 1500 MiB must be at most exec.map_share_mib (1024 MiB)"));
}

TEST(LoadConfig, CrossFieldRuleSkipsKeysThatAreAlreadyWrong) {
  // max_m is invalid and holds its default; "min_m must be less than max_m (5)" would mislead.
  EXPECT_THAT(problems("[view]\nmin_m = 10\nmax_m = \"far\"\n"),
              ElementsAre(HasSubstr("view.max_m: \"far\" is a string")));
}

// ---- many problems, syntax, limits -------------------------------------------------------------

TEST(LoadConfig, CollectsEveryProblemInFileOrder) {
  const auto p = problems(R"([view]
max_m = 100
min_m = -1
[lidar]
return_mode = "first"
[bogus]
[exec]
base_rate_hz = 0
map_share_mib = 4096
)");
  ASSERT_THAT(p, SizeIs(6));
  EXPECT_THAT(p[0], HasSubstr("view.max_m: 100 is out of range"));
  EXPECT_THAT(p[1], HasSubstr("view.min_m: -1 is out of range"));
  EXPECT_THAT(p[2], HasSubstr("lidar.return_mode: \"first\""));
  EXPECT_THAT(p[3], HasSubstr("bogus: unknown section"));
  EXPECT_THAT(p[4], HasSubstr("exec.base_rate_hz: 0 is out of range"));
  EXPECT_THAT(p[5], HasSubstr("exec.map_share_mib: 4096 MiB must be less than exec.memory_budget_mib"));
}

TEST(LoadConfig, ProblemsCarryTheirPosition) {
  const LoadResult r = loadConfig("[view]\n\ncone_deg = 95\n", "t.toml");
  ASSERT_THAT(r.problems, SizeIs(1));
  EXPECT_EQ(r.problems[0].key, "view.cone_deg");
  EXPECT_EQ(r.problems[0].message, "95 is out of range [0, 89] deg");
  EXPECT_EQ(r.problems[0].line, 3u);
  EXPECT_EQ(r.problems[0].column, 12u);
}

TEST(LoadConfig, SyntaxErrorGivesLineAndColumn) {
  const LoadResult r = loadConfig("[view]\ncone_deg = 20\nmax_m = = 5\n", "bad.toml");
  ASSERT_THAT(r.problems, SizeIs(1));
  EXPECT_EQ(r.problems[0].key, "");
  EXPECT_EQ(r.problems[0].line, 3u);
  EXPECT_GT(r.problems[0].column, 0u);
  const std::string line = formatProblem("bad.toml", r.problems[0]);
  EXPECT_THAT(line, ::testing::StartsWith("bad.toml:3:"));
  EXPECT_THAT(line, HasSubstr(": syntax error: "));
  EXPECT_EQ(line.find('\n'), std::string::npos);
}

TEST(LoadConfig, SyntaxErrors) {
  for (const char* text : {"[view\n", "view.cone_deg = \n", "[view]\ncone_deg = 1\ncone_deg = 2\n",
                           "[view]\n[view]\n", "x = \"unterminated\n", "= 3\n", "\xff\xfe",
                           "[mission]\nwaypoints = [[1, 2, 3]\n",
                           // toml++ 3.3 asserts on these table headers unless its asserts are off
                           // (see core/config/toml_check.hpp); found by the fuzzer.
                           "[(avlink]\n", "[[[1]]]", "[[=", "[[[]]", "[ (a]", "[[ =]]",
                           // ... and reaches __builtin_unreachable() for some code points after a
                           // value (U+03DA, U+00E9, U+3001, U+FEFE) unless that is defused too.
                           "[view]\ncone_deg = 0\xcf\x9a\n", "[view]\ncone_deg = 0\xc3\xa9\n",
                           "a = 1\xe3\x80\x81\n", "a = 1\xef\xbb\xbe\n"}) {
    const LoadResult r = loadConfig(text, "s.toml");
    ASSERT_THAT(r.problems, SizeIs(1)) << text;
    EXPECT_THAT(formatProblem("s.toml", r.problems[0]), HasSubstr("syntax error")) << text;
    EXPECT_GT(r.problems[0].line, 0u) << text;
  }
}

TEST(LoadConfig, DeepNestingDoesNotCrash) {
  const std::string deep = "[mission]\nwaypoints = " + std::string(5000, '[') + std::string(5000, ']') + "\n";
  EXPECT_FALSE(loadConfig(deep, "deep.toml").ok());
  const std::string tables = "x = " + std::string(3000, '{') + "\n";
  EXPECT_FALSE(loadConfig(tables, "deep.toml").ok());
}

TEST(LoadConfig, OversizeTextIsRefused) {
  const std::string big(kMaxConfigBytes + 1, '#');
  EXPECT_THAT(lines(loadConfig(big, "big.toml")),
              ElementsAre("t.toml: the file is 1048577 bytes long, at most 1048576"));
}

TEST(LoadConfig, ProblemCountIsCapped) {
  std::string text = "[view]\n";
  for (int i = 0; i < 500; ++i) text += "k" + std::to_string(i) + " = 1\n";
  const LoadResult r = loadConfig(text, "many.toml");
  ASSERT_THAT(r.problems, SizeIs(kMaxProblems + 1));
  EXPECT_EQ(formatProblem("many.toml", r.problems.back()), "many.toml: 400 more problems not listed");
}

// ---- formatting and paths ----------------------------------------------------------------------

TEST(FormatProblem, Forms) {
  EXPECT_EQ(formatProblem("a.toml", Problem{"view.min_m", "bad", 3, 4}), "a.toml: view.min_m: bad");
  EXPECT_EQ(formatProblem("a.toml", Problem{"", "syntax error: x", 3, 4}), "a.toml:3:4: syntax error: x");
  EXPECT_EQ(formatProblem("a.toml", Problem{"", "too big", 0, 0}), "a.toml: too big");
  const std::vector<Problem> two{{"a", "x"}, {"b", "y"}};
  EXPECT_EQ(formatProblems("f", two), "f: a: x\nf: b: y\n");
}

TEST(ResolveBeside, PathsAreTakenFromTheConfigFolder) {
  EXPECT_EQ(resolveBeside("config/companion.toml", "schedule.toml"), "config/schedule.toml");
  EXPECT_EQ(resolveBeside("/etc/gatsbi/companion.toml", "keys/k"), "/etc/gatsbi/keys/k");
  EXPECT_EQ(resolveBeside("companion.toml", "schedule.toml"), "schedule.toml");
  EXPECT_EQ(resolveBeside("config/companion.toml", "/abs/schedule.toml"), "/abs/schedule.toml");
  EXPECT_EQ(resolveBeside("config/companion.toml", ""), "");
  EXPECT_EQ(resolveBeside("", "schedule.toml"), "schedule.toml");
}

TEST(ToString, EnumsSpellAsInTheFile) {
  EXPECT_EQ(toString(ReturnMode::kDual), "dual");
  EXPECT_EQ(toString(Autopilot::kArdupilot), "ardupilot");
  EXPECT_EQ(toString(CameraTrigger::kDigicamControl), "digicam_control");
  EXPECT_EQ(toString(CameraMount::kDown), "down");
}

}  // namespace
}  // namespace gatsbi::config
