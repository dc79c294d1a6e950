#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "maam/error.hpp"
#include "maam/io/waypoint_reader.hpp"

namespace {

namespace fs = std::filesystem;

class WaypointReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("maam_reader_" + std::string(info->name()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  //! The InputError message of reading the folder, or "" when it read fine.
  std::string error_of(const maam::WaypointReaderOptions& options = {}) const {
    try {
      maam::read_waypoint_folder(dir_, options);
    } catch (const maam::InputError& e) {
      return e.what();
    }
    return {};
  }
  fs::path dir_;
};

std::vector<maam::Waypoint> all_waypoints(const maam::PrintJob& job) {
  std::vector<maam::Waypoint> out;
  for (const auto& layer : job.layers)
    for (const auto& path : layer.toolpaths) out.insert(out.end(), path.waypoints.begin(), path.waypoints.end());
  return out;
}

//! Layer text with `count` waypoints along x at `step_mm`, `down` of them with a downward normal.
std::string line_layer(int count, double step_mm, int down = 0) {
  std::ostringstream s;
  for (int i = 0; i < count; ++i) s << i * step_mm << " 0 1 0 0 " << (i < down ? "-1" : "1") << "\n";
  return s.str();
}

TEST_F(WaypointReaderTest, NaturalOrderAndSupportSuffix) {
  for (const char* name : {"10201", "100S", "2", "10200", "1000S", "9"}) write(std::string(name) + ".txt", "0 0 0 0 0 1\n");
  // Not layer files: not read; the .txt ones among them are listed, so a misnamed layer shows.
  write("notes.md", "hello");
  write("README", "x");
  write("12a.txt", "not a layer");
  write("S.txt", "0 0 0 0 0 1\n");
  write("5.obj", "v 0 0 0\n");
  fs::create_directories(dir_ / "7.txt");  // a folder named like a layer

  const maam::PrintJob job = maam::read_waypoint_folder(dir_, {});
  std::vector<std::string> names;
  std::vector<bool> support;
  for (const auto& layer : job.layers) {
    names.push_back(layer.name);
    support.push_back(layer.support);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"2", "9", "100S", "1000S", "10200", "10201"}));
  EXPECT_EQ(support, (std::vector<bool>{false, false, true, true, false, false}));
  EXPECT_EQ(job.layers[2].source.filename(), "100S.txt");
  EXPECT_EQ(job.files_not_read, (std::vector<std::string>{"12a.txt", "S.txt"}));
}

TEST_F(WaypointReaderTest, LinesIdsAndDefaults) {
  write("0.txt", "1 2 3 0 0 1\n\n  \t \r\n4\t5 6   0 0 2\r\n7 8 9 0 0 1");  // blank, CRLF, tabs, no final newline
  write("1.txt", "+1 2 3.5 0 0 1\n1 2 4.5e0 0 0 1\n");
  maam::WaypointReaderOptions options;
  options.default_width_mm = 0.45;
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, options);
  ASSERT_EQ(job.layers.size(), 2u);
  const auto waypoints = all_waypoints(job);
  ASSERT_EQ(waypoints.size(), 5u);
  EXPECT_EQ(job.waypoints_read, 5u);
  EXPECT_TRUE(job.skipped.empty());
  const std::vector<std::uint32_t> lines = {1, 4, 5, 1, 2};
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    EXPECT_EQ(waypoints[i].id, i);
    EXPECT_EQ(waypoints[i].source_line, lines[i]);
    EXPECT_DOUBLE_EQ(waypoints[i].width_mm, 0.45);
    EXPECT_DOUBLE_EQ(waypoints[i].thickness_mm, 0.0);
  }
  EXPECT_EQ(waypoints[1].position_mm, maam::Vec3(4, 5, 6));
  EXPECT_NEAR((waypoints[1].orientation - maam::Vec3(0, 0, 1)).norm(), 0.0, 1e-15);  // normalized
  EXPECT_EQ(waypoints[3].position_mm, maam::Vec3(1, 2, 3.5));
}

TEST_F(WaypointReaderTest, NormalsAreNormalized) {
  write("0.txt", "0 0 0 3 0 4\n");
  const auto w = all_waypoints(maam::read_waypoint_folder(dir_, {}));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0].orientation.x(), 0.6, 1e-15);
  EXPECT_NEAR(w[0].orientation.z(), 0.8, 1e-15);
}

TEST_F(WaypointReaderTest, YUpConversion) {
  write("0.txt", "1 2 3 0 1 0\n4 5 6 0.6 0.8 0\n");
  maam::WaypointReaderOptions options;
  options.up_axis = maam::UpAxis::y;
  const auto w = all_waypoints(maam::read_waypoint_folder(dir_, options));
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].position_mm, maam::Vec3(1, -3, 2));  // y' = -z, z' = y
  EXPECT_NEAR((w[0].orientation - maam::Vec3(0, 0, 1)).norm(), 0.0, 1e-15);
  EXPECT_EQ(w[1].position_mm, maam::Vec3(4, -6, 5));
  EXPECT_NEAR((w[1].orientation - maam::Vec3(0.6, 0, 0.8)).norm(), 0.0, 1e-15);
}

TEST_F(WaypointReaderTest, FlipNeedsMoreThanTheShareDown) {
  write("0.txt", line_layer(100, 0.5, 20));  // exactly 20%: kept
  write("1.txt", line_layer(100, 0.5, 21));  // 21%: flipped
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, {});
  EXPECT_EQ(job.layers_flipped, 1u);
  const auto& kept = job.layers[0].toolpaths[0].waypoints;
  const auto& flipped = job.layers[1].toolpaths[0].waypoints;
  EXPECT_LT(kept[0].orientation.z(), 0.0);
  EXPECT_GT(kept[50].orientation.z(), 0.0);
  EXPECT_GT(flipped[0].orientation.z(), 0.0);   // the 21 down ones now point up ...
  EXPECT_LT(flipped[50].orientation.z(), 0.0);  // ... and the rest down: the whole layer flipped
}

TEST_F(WaypointReaderTest, FlipIsDecidedAfterTheUpAxisConversion) {
  // Z-up the normals point up; read Y-up their ny becomes nz, and 3 of 10 point down.
  std::ostringstream s;
  for (int i = 0; i < 10; ++i) s << i * 0.5 << " 0 0 0 " << (i < 3 ? "-0.6" : "0.6") << " 0.8\n";
  write("0.txt", s.str());
  EXPECT_EQ(maam::read_waypoint_folder(dir_, {}).layers_flipped, 0u);
  maam::WaypointReaderOptions options;
  options.up_axis = maam::UpAxis::y;
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, options);
  EXPECT_EQ(job.layers_flipped, 1u);
  EXPECT_NEAR(job.layers[0].toolpaths[0].waypoints[0].orientation.z(), 0.6, 1e-12);
}

TEST_F(WaypointReaderTest, JumpStartsANewToolpathFiveOrSixMillimetres) {
  // Steps: 5.0 (same path), 5.5 (new on a model layer, same on support), 6.5 (new on both).
  const std::string text = "0 0 0 0 0 1\n5 0 0 0 0 1\n10.5 0 0 0 0 1\n17 0 0 0 0 1\n";
  write("0.txt", text);
  write("1S.txt", text);
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, {});
  ASSERT_EQ(job.layers.size(), 2u);
  ASSERT_EQ(job.layers[0].toolpaths.size(), 3u);
  EXPECT_EQ(job.layers[0].toolpaths[0].waypoints.size(), 2u);
  EXPECT_EQ(job.layers[0].toolpaths[1].waypoints.size(), 1u);
  ASSERT_TRUE(job.layers[1].support);
  ASSERT_EQ(job.layers[1].toolpaths.size(), 2u);
  EXPECT_EQ(job.layers[1].toolpaths[0].waypoints.size(), 3u);
  EXPECT_EQ(job.layers[1].toolpaths[1].waypoints.size(), 1u);
  EXPECT_EQ(job.layers[1].toolpaths[1].waypoints[0].source_line, 4u);
}

TEST_F(WaypointReaderTest, ConsecutiveDuplicatesAreMergedKeepingTheFirst) {
  write("0.txt", "0 0 0 0 0 1\n1 0 0 0 0 1\n1 0 0 0 1 1\n1 0 0 1 0 1\n2 0 0 0 0 1\n1 0 0 0 0 1\n");
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, {});
  EXPECT_EQ(job.duplicates_merged, 2u);
  EXPECT_EQ(job.waypoints_read, 6u);
  const auto w = all_waypoints(job);
  ASSERT_EQ(w.size(), 4u);  // a revisit after another point is not a duplicate
  EXPECT_EQ(w[1].source_line, 2u);
  EXPECT_NEAR((w[1].orientation - maam::Vec3(0, 0, 1)).norm(), 0.0, 1e-15);
  EXPECT_EQ(w[2].id, 2u);
  EXPECT_EQ(w[2].source_line, 5u);
}

TEST_F(WaypointReaderTest, RecoverableWaypointsAreSkippedWithReasons) {
  write("3.txt", "0 0 0 0 0 1\nnan 0 0 0 0 1\n1 0 0 0 0 0\n2 0 0 0 inf 1\n3 0 0 0 0 1\n4 0 1e999 0 0 1\n");
  const maam::PrintJob job = maam::read_waypoint_folder(dir_, {});
  EXPECT_EQ(job.waypoints_read, 6u);
  ASSERT_EQ(job.skipped.size(), 4u);
  EXPECT_EQ(job.skipped[0].line, 2u);
  EXPECT_NE(job.skipped[0].reason.find("column 1 (x)"), std::string::npos) << job.skipped[0].reason;
  EXPECT_EQ(job.skipped[1].line, 3u);
  EXPECT_NE(job.skipped[1].reason.find("zero-length normal"), std::string::npos) << job.skipped[1].reason;
  EXPECT_EQ(job.skipped[2].line, 4u);
  EXPECT_NE(job.skipped[2].reason.find("column 5 (ny)"), std::string::npos) << job.skipped[2].reason;
  EXPECT_EQ(job.skipped[3].line, 6u);
  EXPECT_NE(job.skipped[0].file.find("3.txt"), std::string::npos);
  const auto w = all_waypoints(job);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[1].id, 1u);  // ids count kept waypoints only
  EXPECT_EQ(w[1].source_line, 5u);
}

TEST_F(WaypointReaderTest, MissingFolderIsAnError) {
  const fs::path missing = dir_ / "no_such_folder";
  try {
    maam::read_waypoint_folder(missing, {});
    FAIL() << "expected InputError";
  } catch (const maam::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_folder"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
}

TEST_F(WaypointReaderTest, FileInsteadOfFolderIsAnError) {
  write("0.txt", "0 0 0 0 0 1\n");
  try {
    maam::read_waypoint_folder(dir_ / "0.txt", {});
    FAIL() << "expected InputError";
  } catch (const maam::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("0.txt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a folder"), std::string::npos) << e.what();
  }
}

TEST_F(WaypointReaderTest, FolderWithoutLayerFilesIsAnError) {
  write("readme.md", "0 0 0 0 0 1\n");
  const std::string message = error_of();
  EXPECT_NE(message.find(dir_.filename().string()), std::string::npos) << message;
  EXPECT_NE(message.find("no layer files"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, NonNumericFieldNamesFileLineAndColumn) {
  write("0.txt", "0 0 0 0 0 1\n");
  write("bad.txt", "x");  // ignored: not a layer name
  write("4.txt", "0 0 0 0 0 1\n\n1 0 abc 0 0 1\n");
  const std::string message = error_of();
  EXPECT_NE(message.find("4.txt:3"), std::string::npos) << message;
  EXPECT_NE(message.find("column 3 (z)"), std::string::npos) << message;
  EXPECT_NE(message.find("'abc'"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, CommaDecimalIsNotANumber) {
  write("0.txt", "0 0 0 0 0 1\n0,5 0 0 0 0 1\n");
  const std::string message = error_of();
  EXPECT_NE(message.find("0.txt:2"), std::string::npos) << message;
  EXPECT_NE(message.find("column 1 (x)"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, TooFewColumnsNamesTheMissingColumn) {
  write("12.txt", "0 0 0 0 0 1\n1 2 3 0 0\n");
  const std::string message = error_of();
  EXPECT_NE(message.find("12.txt:2"), std::string::npos) << message;
  EXPECT_NE(message.find("5 columns"), std::string::npos) << message;
  EXPECT_NE(message.find("column 6 (nz) is missing"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, TooManyColumnsSaysSo) {
  write("7S.txt", "0 0 0 0 0 1\n0 0 0 0 0 1 0.2 0.7\n");
  const std::string message = error_of();
  EXPECT_NE(message.find("7S.txt:2"), std::string::npos) << message;
  EXPECT_NE(message.find("8 columns"), std::string::npos) << message;
  EXPECT_NE(message.find("remove the extra columns"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, EmptyLayerFileNamesTheFile) {
  write("0.txt", "0 0 0 0 0 1\n");
  write("1.txt", "\n  \n");
  const std::string message = error_of();
  EXPECT_NE(message.find("1.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("no waypoints"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, LayerWithEveryWaypointSkippedIsAnError) {
  write("0.txt", "0 0 0 0 0 1\n");
  write("2.txt", "0 0 0 0 0 0\nnan 0 0 0 0 1\n");
  const std::string message = error_of();
  EXPECT_NE(message.find("2.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("all 2 waypoints were skipped"), std::string::npos) << message;
}

TEST_F(WaypointReaderTest, FirstBadFileInPrintOrderIsReportedForAnyThreadCount) {
  for (int i = 0; i < 12; ++i) write(std::to_string(i) + ".txt", line_layer(50, 0.5));
  write("9.txt", "0 0 0 0 0 1\n1 0 0 x 0 1\n");
  write("11.txt", "0 0 0 0 0\n");
  for (unsigned threads : {1u, 2u, 5u}) {
    maam::WaypointReaderOptions options;
    options.threads = threads;
    const std::string message = error_of(options);
    EXPECT_NE(message.find("9.txt:2"), std::string::npos) << threads << " threads: " << message;
  }
}

TEST_F(WaypointReaderTest, ResultDoesNotDependOnThreadCount) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  for (int layer = 0; layer < 23; ++layer) {
    std::ostringstream s;
    s.precision(9);
    for (int i = 0; i < 400; ++i) s << u(rng) * 0.2 << ' ' << u(rng) << ' ' << layer * 0.3 << ' ' << u(rng) << ' '
                                    << u(rng) << ' ' << u(rng) << '\n';
    write(std::to_string(layer * 100) + (layer % 3 == 0 ? "S" : "") + ".txt", s.str());
  }
  maam::WaypointReaderOptions one;
  one.threads = 1;
  const maam::PrintJob a = maam::read_waypoint_folder(dir_, one);
  maam::WaypointReaderOptions three;
  three.threads = 3;
  const maam::PrintJob b = maam::read_waypoint_folder(dir_, three);
  ASSERT_EQ(a.layers.size(), b.layers.size());
  EXPECT_EQ(a.layers_flipped, b.layers_flipped);
  for (std::size_t l = 0; l < a.layers.size(); ++l) {
    EXPECT_EQ(a.layers[l].name, b.layers[l].name);
    ASSERT_EQ(a.layers[l].toolpaths.size(), b.layers[l].toolpaths.size());
    EXPECT_GT(a.layers[l].toolpaths.size(), 1u);  // random points jump a lot
  }
  const auto wa = all_waypoints(a);
  const auto wb = all_waypoints(b);
  ASSERT_EQ(wa.size(), 23u * 400u);
  ASSERT_EQ(wa.size(), wb.size());
  for (std::size_t i = 0; i < wa.size(); ++i) {
    ASSERT_EQ(wa[i].position_mm, wb[i].position_mm);
    ASSERT_EQ(wa[i].orientation, wb[i].orientation);
    ASSERT_EQ(wa[i].id, wb[i].id);
  }
}

fs::path reference_model(const char* name) {
  return fs::path(MAAM_SHARED_DIR) / "datasets/maam-reference/models" / name / "waypoint";
}

TEST(WaypointReaderReference, SimpleCurve) {
  const fs::path folder = reference_model("simple_curve");
  if (!fs::is_directory(folder)) GTEST_SKIP() << "reference data not found at " << folder;
  const maam::PrintJob job = maam::read_waypoint_folder(folder, {});
  EXPECT_EQ(job.layers.size(), 20u);
  EXPECT_EQ(job.waypoint_count(), 41494u);
  EXPECT_EQ(job.waypoints_read, 41494u);
  EXPECT_TRUE(job.skipped.empty());
  EXPECT_EQ(job.layers.front().name, "0");
  EXPECT_EQ(job.layers.back().name, "19");
  const auto w = all_waypoints(job);
  EXPECT_EQ(w.back().id, 41493u);
  for (const auto& p : w) ASSERT_NEAR(p.orientation.norm(), 1.0, 1e-12);
}

TEST(WaypointReaderReference, BunnyHeadYUp) {
  const fs::path folder = reference_model("bunnyHead");
  if (!fs::is_directory(folder)) GTEST_SKIP() << "reference data not found at " << folder;
  maam::WaypointReaderOptions options;
  options.up_axis = maam::UpAxis::y;
  const maam::PrintJob job = maam::read_waypoint_folder(folder, options);
  EXPECT_EQ(job.layers.size(), 250u);
  std::size_t support = 0;
  for (const auto& layer : job.layers) support += layer.support ? 1u : 0u;
  EXPECT_EQ(support, 98u);
  EXPECT_EQ(job.waypoint_count(), 296168u);
  EXPECT_EQ(job.layers.front().name, "100S");
  EXPECT_EQ(job.layers[9].name, "1000S");
  EXPECT_EQ(job.layers.back().name, "26300");
  // After flipping, most normals of every layer point up.
  for (const auto& layer : job.layers) {
    std::size_t down = 0, total = 0;
    for (const auto& path : layer.toolpaths)
      for (const auto& p : path.waypoints) {
        down += p.orientation.z() < 0 ? 1u : 0u;
        ++total;
      }
    EXPECT_LE(down * 5, total) << "layer " << layer.name;
  }
}

}  // namespace
