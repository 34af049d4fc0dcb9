// CSV files of a recording: round trips, deterministic bytes, and strict validation with
// messages that name the file, line and column.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "tvp/recording/csv.hpp"
#include "tvp/recording/files.hpp"

namespace tvp::recording {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("tvp-recording-test-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Expects fn() to throw a std::runtime_error whose one-line message contains every part.
template <typename Fn>
void expect_error(Fn fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
  }
}

TEST(Csv, FixedFormattingIsDeterministicAndHasNoNegativeZero) {
  std::string s;
  append_fixed(s, -0.0000001, 3);
  EXPECT_EQ(s, "0.000");
  s.clear();
  append_fixed(s, 1.0 / 3.0, 9);
  EXPECT_EQ(s, "0.333333333");
  s.clear();
  append_fixed(s, -12.5, 1);
  EXPECT_EQ(s, "-12.5");
  s.clear();
  append_fixed(s, std::nan(""), 3);
  EXPECT_EQ(s, "");
  EXPECT_EQ(parse_double("1e3").value(), 1000.0);
  EXPECT_FALSE(parse_double("nan").has_value());
  EXPECT_FALSE(parse_double("1.5x").has_value());
  EXPECT_FALSE(parse_int("12.0").has_value());
  EXPECT_EQ(parse_int("+42").value(), 42);
}

TEST(Csv, TableToleratesCrlfSpacesAndBlankLines) {
  const CsvTable t = CsvTable::parse("a, b ,c\r\n1,2,3\r\n\r\n 4 ,5,\r\n", "mem.csv");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.cell(1, 0), "4");
  EXPECT_EQ(t.cell(1, 2), "");
  EXPECT_EQ(t.line_of(1), 4);
  EXPECT_EQ(t.require_column("b"), 1u);
  // Short texts live in the string's inline buffer: copies and moves must stay valid.
  CsvTable small = CsvTable::parse("x,y\n1,2\n", "small.csv");
  const CsvTable copy = small;
  const CsvTable moved = std::move(small);
  EXPECT_EQ(copy.cell(0, 1), "2");
  EXPECT_EQ(moved.cell(0, 0), "1");
}

TEST(Frames, OptionalUtcColumnRoundTrips) {
  TempDir d;
  std::vector<FrameRow> rows;
  for (int i = 0; i < 5; ++i) {
    FrameRow row;
    row.index = i;
    row.t_ns = 1'000'000'000 + i * 33'333'333LL;
    if (i != 1) row.utc_ns = 1'717'236'000'000'000'000 + i * 33'333'333LL;
    rows.push_back(row);
  }
  write_frames_csv(d.file("u.csv"), rows);
  const auto back = read_frames_csv(d.file("u.csv"));
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(back[i].utc_ns, rows[i].utc_ns) << i;
  // Without any UTC the file keeps the two conventional columns.
  for (auto& r : rows) r.utc_ns.reset();
  write_frames_csv(d.file("n.csv"), rows);
  std::ifstream in(d.file("n.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "index,t_ns");
  // A UTC before 1970 is an error naming the file and column.
  std::ofstream(d.file("bad.csv")) << "index,t_ns,utc_ns\n0,100,-5\n";
  try {
    read_frames_csv(d.file("bad.csv"));
    FAIL() << "expected an error";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("utc_ns"), std::string::npos) << e.what();
  }
}

TEST(Frames, RoundTripIsByteIdentical) {
  TempDir d;
  std::vector<FrameRow> rows;
  for (int i = 0; i < 50; ++i) {
    FrameRow row;
    row.index = i;
    row.t_ns = 1'000'000'000 + i * 33'333'333LL + (i % 3);
    rows.push_back(row);
  }
  write_frames_csv(d.file("a.csv"), rows);
  const auto back = read_frames_csv(d.file("a.csv"));
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(back[i].t_ns, rows[i].t_ns);
  write_frames_csv(d.file("b.csv"), back);
  EXPECT_EQ(slurp(d.file("a.csv")), slurp(d.file("b.csv")));
}

TEST(Frames, ValidationNamesFileLineAndColumn) {
  TempDir d;
  const std::string p = d.file("frames.csv");
  spit(p, "index\n0\n");
  expect_error([&] { read_frames_csv(p); }, {p, "missing column 't_ns'"});
  spit(p, "index,t_ns\n0,100\n1,90\n");
  expect_error([&] { read_frames_csv(p); }, {p + ":3", "'t_ns'", "not after"});
  spit(p, "index,t_ns\n0,100\n1,12x\n");
  expect_error([&] { read_frames_csv(p); }, {p + ":3", "column 't_ns' (2)", "'12x'"});
  spit(p, "index,t_ns\n0,100\n2,200\n");
  expect_error([&] { read_frames_csv(p); }, {p + ":3", "'index'", "expected 1"});
  spit(p, "index,t_ns\n0,100,7\n");
  expect_error([&] { read_frames_csv(p); }, {p + ":2", "3 cells"});
  spit(p, "index,t_ns\n0,\n");
  expect_error([&] { read_frames_csv(p); }, {p + ":2", "empty cell"});
  spit(p, "");
  expect_error([&] { read_frames_csv(p); }, {p, "empty file"});
  expect_error([&] { read_frames_csv(d.file("absent.csv")); }, {"absent.csv", "cannot open"});
}

TEST(Telemetry, StreamsAtDifferentRatesRoundTrip) {
  TempDir d;
  TelemetryLog log;
  for (int k = 0; k < 100; ++k)
    log.attitude.push_back({1'000'000'000LL + k * 20'000'000LL + 3'000'000, 0.01 * k, -0.002 * k, 3.0 - 0.01 * k});
  for (int k = 0; k < 40; ++k) log.height.push_back({1'000'000'000LL + k * 50'000'000LL + 3'000'000, 220.0 + 0.1 * k});
  write_telemetry_csv(d.file("t.csv"), log);
  const std::string text = slurp(d.file("t.csv"));
  // Samples of both streams at the same instant share a row (every 100 ms here).
  EXPECT_NE(text.find("\n1003000000,0.000000000,0.000000000,171.887338539,220.000000\n"), std::string::npos) << text.substr(0, 200);
  EXPECT_NE(text.find("\n1023000000,0.572957795,-0.114591559,171.314380744,\n"), std::string::npos);
  const TelemetryLog back = read_telemetry_csv(d.file("t.csv"));
  ASSERT_EQ(back.attitude.size(), log.attitude.size());
  ASSERT_EQ(back.height.size(), log.height.size());
  for (std::size_t k = 0; k < log.attitude.size(); ++k) {
    EXPECT_EQ(back.attitude[k].t_ns, log.attitude[k].t_ns);
    EXPECT_NEAR(back.attitude[k].roll_rad, log.attitude[k].roll_rad, 1e-10);
    EXPECT_NEAR(back.attitude[k].yaw_rad, log.attitude[k].yaw_rad, 1e-10);
  }
  for (std::size_t k = 0; k < log.height.size(); ++k) EXPECT_NEAR(back.height[k].height_m, log.height[k].height_m, 1e-6);
  write_telemetry_csv(d.file("u.csv"), back);
  EXPECT_EQ(text, slurp(d.file("u.csv")));
}

TEST(Telemetry, ValidationErrors) {
  TempDir d;
  const std::string p = d.file("telemetry.csv");
  spit(p, "t_ns,roll_deg,pitch_deg,baro_alt_m\n1,0,0,1\n");
  expect_error([&] { read_telemetry_csv(p); }, {p, "missing column 'yaw_deg'"});
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n1,0,0,,5\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":2", "partial attitude"});
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n10,0,0,0,\n5,,,,3\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "time order"});
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n10,0,0,0,\n10,1,1,1,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "attitude sample"});
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n10,0,abc,0,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":2", "column 'pitch_deg' (3)", "'abc'"});
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n10,,,,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":2", "neither"});
  // Same instant in two rows (other equipment logs streams separately): accepted.
  spit(p, "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m,extra\n10,1,2,3,,x\n10,,,,7.5,y\n");
  const auto log = read_telemetry_csv(p);
  ASSERT_EQ(log.attitude.size(), 1u);
  ASSERT_EQ(log.height.size(), 1u);
  EXPECT_DOUBLE_EQ(log.height[0].height_m, 7.5);
}

TEST(Telemetry, ValuesOutsideThePhysicalRangeAreErrorsNotWrappedOrKept) {
  TempDir d;
  const std::string p = d.file("telemetry.csv");
  const std::string head = "t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m\n10,0,0,0,5\n";
  spit(p, head + "20,720,0,0,\n");  // would wrap silently to 0°
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "column 'roll_deg' (2)", "720.000", "[-180, 180]"});
  spit(p, head + "20,1e308,0,0,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "column 'roll_deg' (2)", "outside"});
  spit(p, head + "20,0,95,0,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "column 'pitch_deg' (3)", "[-90, 90]"});
  spit(p, head + "20,0,0,400,\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "column 'yaw_deg' (4)"});
  spit(p, head + "20,,,,1e308\n");
  expect_error([&] { read_telemetry_csv(p); }, {p + ":3", "column 'baro_alt_m' (5)", "metres"});
  // The limits themselves are valid (a compass yaw of 359°, pitch straight down).
  spit(p, head + "20,-180,-90,359,19999\n");
  const auto log = read_telemetry_csv(p);
  ASSERT_EQ(log.attitude.size(), 2u);
  EXPECT_DOUBLE_EQ(log.height.back().height_m, 19999.0);
}

TEST(Csv, MessagesNameTheRealProblem) {
  TempDir d;
  // A UTF-8 byte-order mark (spreadsheets write one) belongs to no column name.
  const std::string frames = d.file("frames.csv");
  spit(frames, "\xEF\xBB\xBFindex,t_ns\n0,100\n1,200\n");
  const auto rows = read_frames_csv(frames);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].t_ns, 200);
  // Only a header: the frames file is what is empty, not the video.
  spit(frames, "index,t_ns\n");
  expect_error([&] { read_frames_csv(frames); }, {frames, "no frame rows"});
  // A directory where a CSV file is expected.
  const std::string dir = d.file("telemetry.csv");
  fs::create_directories(dir);
  expect_error([&] { read_telemetry_csv(dir); }, {dir, "is a directory"});
}

TEST(Truth, RoundTripWithOptionalColumns) {
  TempDir d;
  std::vector<TruthRow> rows;
  for (int k = 0; k < 5; ++k) {
    TruthRow r;
    r.t_ns = 1'000'000'000LL + k;
    r.uav_ned_m = Eigen::Vector3d(0.1 * k, -0.2 * k, -220.0 + k);
    r.yaw_rad = 0.5;
    r.geodetic = geometry::GeodeticPoint{47.1 + 1e-6 * k, 8.5, 650.0 + k};
    r.roll_rad = 0.01;
    r.pitch_rad = -0.02;
    r.target_visible = k != 2;
    if (k != 2) r.target_px = Eigen::Vector2d(640.25 + k, 360.5);
    r.target_size_px = 12.5;
    rows.push_back(r);
  }
  write_truth_csv(d.file("truth.csv"), rows);
  const auto back = read_truth_csv(d.file("truth.csv"));
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_NEAR(back[3].uav_ned_m->x(), 0.3, 1e-9);
  EXPECT_NEAR(back[3].geodetic->lat_deg, 47.100003, 1e-10);
  EXPECT_NEAR(*back[3].yaw_rad, 0.5, 1e-10);
  EXPECT_FALSE(*back[2].target_visible);
  EXPECT_FALSE(back[2].target_px.has_value());
  EXPECT_NEAR(back[4].target_px->x(), 644.25, 1e-9);
  write_truth_csv(d.file("again.csv"), back);
  EXPECT_EQ(slurp(d.file("truth.csv")), slurp(d.file("again.csv")));

  // An RTK track with only geodetic columns is a valid reference too.
  spit(d.file("rtk.csv"), "t_ns,lat_deg,lon_deg,alt_m\n5,47.0,8.0,600.0\n");
  const auto rtk = read_truth_csv(d.file("rtk.csv"));
  EXPECT_FALSE(rtk[0].uav_ned_m.has_value());
  EXPECT_TRUE(rtk[0].geodetic.has_value());
  spit(d.file("bad.csv"), "t_ns,north_m,east_m\n5,1,2\n");
  expect_error([&] { read_truth_csv(d.file("bad.csv")); }, {"bad.csv", "missing column 'down_m'"});
  spit(d.file("bad.csv"), "t_ns,yaw_deg\n5,1\n");
  expect_error([&] { read_truth_csv(d.file("bad.csv")); }, {"bad.csv", "north_m,east_m,down_m"});
}

TEST(Fixes, RoundTripOfEveryField) {
  TempDir d;
  std::vector<Fix> fixes(3);
  fixes[0].t_ns = 100;
  fixes[0].valid = true;
  fixes[0].status = FixStatus::ok;
  fixes[0].uav_ned_m = {1.5, -2.25, -219.75};
  fixes[0].lat_deg = 47.123456789;
  fixes[0].lon_deg = 8.987654321;
  fixes[0].alt_m = 870.5;
  fixes[0].yaw_valid = true;
  fixes[0].yaw_rad = -2.5;
  fixes[0].sigma_h_m = 1.2;
  fixes[0].sigma_v_m = 6.0;
  fixes[0].sigma_yaw_rad = 0.01;
  fixes[0].height_m = 219.75;
  fixes[0].height_source = HeightSource::baro;
  fixes[0].target = TargetKind::big;
  fixes[0].mode = SearchMode::tracking;
  fixes[0].score = 0.8765;
  fixes[1].t_ns = 200;
  fixes[1].status = FixStatus::no_target;
  fixes[1].mode = SearchMode::growing;
  fixes[2].t_ns = 300;
  fixes[2].valid = true;
  fixes[2].status = FixStatus::ok;
  fixes[2].target = TargetKind::small;
  fixes[2].height_source = HeightSource::vision;
  write_fixes_csv(d.file("fixes.csv"), fixes);
  const auto back = read_fixes_csv(d.file("fixes.csv"));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_TRUE(back[0].valid);
  EXPECT_NEAR(back[0].uav_ned_m.z(), -219.75, 1e-9);
  EXPECT_NEAR(back[0].lat_deg, 47.123456789, 1e-10);
  EXPECT_TRUE(back[0].yaw_valid);
  EXPECT_NEAR(back[0].yaw_rad, -2.5, 1e-9);
  EXPECT_EQ(back[0].target, TargetKind::big);
  EXPECT_EQ(back[0].mode, SearchMode::tracking);
  EXPECT_EQ(back[0].height_source, HeightSource::baro);
  EXPECT_NEAR(back[0].score, 0.8765, 1e-9);
  EXPECT_FALSE(back[1].valid);
  EXPECT_FALSE(back[1].yaw_valid);
  EXPECT_EQ(back[1].status, FixStatus::no_target);
  EXPECT_EQ(back[2].target, TargetKind::small);
  write_fixes_csv(d.file("again.csv"), back);
  EXPECT_EQ(slurp(d.file("fixes.csv")), slurp(d.file("again.csv")));

  spit(d.file("bad.csv"),
       "t_ns,valid,north_m,east_m,down_m,lat_deg,lon_deg,alt_m,yaw_deg,sigma_h_m,target,mode\n"
       "1,1,0,0,0,0,0,0,,1,huge,full\n");
  expect_error([&] { read_fixes_csv(d.file("bad.csv")); }, {"bad.csv:2", "column 'target' (11)", "'huge'"});
  spit(d.file("bad.csv"),
       "t_ns,valid,north_m,east_m,down_m,lat_deg,lon_deg,alt_m,yaw_deg,sigma_h_m,target,mode\n"
       "1,maybe,0,0,0,0,0,0,,1,big,full\n");
  expect_error([&] { read_fixes_csv(d.file("bad.csv")); }, {"bad.csv:2", "column 'valid' (2)", "boolean"});
}

}  // namespace
}  // namespace tvp::recording
