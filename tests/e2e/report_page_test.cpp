// The HTML plan report on the dome: every number it shows is the JSON report's, its figures draw
// the segments the report counted, every figure is there, and it needs nothing from outside.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "e2e_support.hpp"
#include "maam/fixtures/sample_shapes.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/pipeline.hpp"

namespace maam {
namespace {

using json = nlohmann::json;

std::string unescape(std::string s) {
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}}) {
    for (std::size_t p = 0; (p = s.find(from, p)) != std::string::npos; p += to.size()) s.replace(p, from.size(), to);
  }
  return s;
}

//! Every value the page tags with its JSON pointer, compared with the report: returns how many.
std::size_t expect_tagged_values_match(const std::string& html, const json& report) {
  const std::regex tagged("<span data-json=\"([^\"]+)\"(?: data-scale=\"([^\"]+)\")?>([^<]*)</span>");
  std::size_t checked = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), tagged); it != std::sregex_iterator(); ++it) {
    const std::string pointer = unescape((*it)[1].str());
    const double scale = (*it)[2].matched ? std::stod((*it)[2].str()) : 1.0;
    const std::string text = unescape((*it)[3].str());
    const json::json_pointer p(pointer);
    if (!report.contains(p)) {
      ADD_FAILURE() << pointer << " is on the page but not in the report";
      continue;
    }
    const json& v = report.at(p);
    ++checked;
    if (v.is_boolean()) EXPECT_EQ(text, v.get<bool>() ? "yes" : "no") << pointer;
    else if (v.is_number_integer() && scale == 1.0) EXPECT_EQ(text, v.dump()) << pointer;
    else if (v.is_number()) {
      const double want = v.get<double>() * scale;
      EXPECT_NEAR(std::stod(text), want, 5e-6 * std::abs(want) + 1e-300) << pointer;
    } else if (v.is_string()) EXPECT_EQ(text, v.get<std::string>()) << pointer;
    else ADD_FAILURE() << pointer << " is not a scalar";
  }
  return checked;
}

std::size_t attribute(const std::string& html, const std::string& element_id, const std::string& name) {
  const std::regex r("id=\"" + element_id + "\"[^>]*" + name + "=\"([0-9]+)\"");
  std::smatch m;
  if (!std::regex_search(html, m, r)) {
    ADD_FAILURE() << "no " << name << " on #" << element_id;
    return 0;
  }
  return std::stoul(m[1].str());
}

void expect_self_contained(const std::string& html) {
  for (const char* external : {"<script", "<link", "@import", "<img", "<iframe", "https:"})
    EXPECT_EQ(html.find(external), std::string::npos) << "the page must need nothing from outside: " << external;
  // The only http: is the SVG namespace name, which browsers never fetch.
  for (std::size_t p = 0; (p = html.find("http:", p)) != std::string::npos; ++p)
    EXPECT_EQ(html.compare(p, 26, "http://www.w3.org/2000/svg"), 0) << html.substr(p, 60);
  const std::regex url("url\\((?!#)");
  EXPECT_FALSE(std::regex_search(html, url)) << "url() other than to an element of the page";
}

class ReportPage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new std::filesystem::path(test::scratch_dir("dome_page"));
    write_reference_model(make_dome({}), *folder_);
    // Three waypoints of the first layer under the platform top: listed and marked as not printed.
    const std::filesystem::path first = *folder_ / "waypoint" / "0.txt";
    test::set_waypoint_z(first, 10, 3, -2.0);
    PipelineOptions o;
    o.input = *folder_ / "waypoint";
    o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
    o.report_html = true;
    o.command_line = "maam-plan --input dome/waypoint --report-html dome.html";
    result_ = new PipelineResult(run_pipeline(o));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*folder_);
    delete folder_;
    delete result_;
  }
  static std::filesystem::path* folder_;
  static PipelineResult* result_;
};
std::filesystem::path* ReportPage::folder_ = nullptr;
PipelineResult* ReportPage::result_ = nullptr;

TEST_F(ReportPage, EveryNumberShownIsTheReports) {
  const json report = json::parse(result_->report_json);
  EXPECT_GT(expect_tagged_values_match(result_->report_html, report), 80u);
  EXPECT_EQ(result_->report_html.find("id=\"consistency\""), std::string::npos) << "figures and report disagree";
  EXPECT_NE(result_->report_html.find("maam-plan --input dome/waypoint --report-html dome.html"), std::string::npos);
}

TEST_F(ReportPage, TheFiguresDrawTheSegmentsTheReportCounted) {
  const json report = json::parse(result_->report_json);
  const std::string& html = result_->report_html;
  for (const char* strategy : {"planned", "baseline"}) {
    const json& e = report["before_after"][strategy];
    const std::string id = std::string("tip-speed-") + strategy;
    EXPECT_EQ(attribute(html, id, "data-segments"), e["extruding_segments"].get<std::size_t>()) << strategy;
    EXPECT_EQ(attribute(html, id, "data-below"), e["below_band"].get<std::size_t>()) << strategy;
    EXPECT_EQ(attribute(html, id, "data-above"), e["above_band"].get<std::size_t>()) << strategy;
  }
  // The comparison leaves the band on the dome: its marks are drawn.
  ASSERT_GT(report["before_after"]["baseline"]["below_band"].get<int>(), 0);
  EXPECT_NE(html.find("class=\"out-of-band\""), std::string::npos);
}

TEST_F(ReportPage, EveryFigureAndMarkIsThere) {
  const std::string& html = result_->report_html;
  for (const char* id : {"summary", "fig-tip-speed", "fig-rotary-axes", "fig-toolpaths", "fig-speed-histogram", "fig-machine",
                         "svg-tip-speed", "svg-rotary-axes", "svg-toolpaths", "svg-speed-histogram", "svg-machine-zero",
                         "svg-machine-planned", "tip-speed-band", "lists"})
    EXPECT_NE(html.find(fmt::format("id=\"{}\"", id)), std::string::npos) << id;
  const json report = json::parse(result_->report_json);
  ASSERT_GT(report["breaks"]["count"].get<int>(), 0);
  ASSERT_GT(report["singular"]["by_kind"]["flip"].get<int>(), 0);
  ASSERT_EQ(report["waypoints"]["not_printed"].get<int>(), 3);
  for (const char* mark : {"class=\"breaks\"", "class=\"singular\"", "class=\"flip\"", "class=\"mark-singular\"",
                           "class=\"mark-break\"", "class=\"mark-not-printed\"", "class=\"part\""})
    EXPECT_NE(html.find(mark), std::string::npos) << mark;
  // Every break is listed with its waypoint.
  for (const json& b : report["breaks"]["list"])
    EXPECT_NE(html.find(fmt::format(">{}</span>", b["waypoint_id"].get<std::size_t>())), std::string::npos);
}

TEST_F(ReportPage, NeedsNothingFromOutside) {
  expect_self_contained(result_->report_html);
  EXPECT_LT(result_->report_html.size(), 2'000'000u);
}

TEST(ReportPageGcodeInput, TheSameFromToolVectorGcode) {
  const std::filesystem::path folder = test::scratch_dir("dome_page_gcode");
  PrintJob job = make_dome({}).job;
  for (Layer& layer : job.layers)
    for (Toolpath& path : layer.toolpaths)
      for (Waypoint& w : path.waypoints) w.thickness_mm = 0.5;  // the fixture leaves it to the reader
  const std::string text = write_toolpath_gcode(job, 1.75, 1200.0);
  std::ofstream(folder / "dome.gcode") << text;
  PipelineOptions o;
  o.input = folder / "dome.gcode";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  o.report_html = true;
  const PipelineResult r = run_pipeline(o);
  const json report = json::parse(r.report_json);
  ASSERT_TRUE(report.contains("before_after"));
  EXPECT_EQ(report["output_check"]["problems"], 0) << "the G-code input's output gets the last check too";
  EXPECT_GT(report["output_check"]["moves_range_checked"].get<std::size_t>(), 1000u);
  EXPECT_GT(expect_tagged_values_match(r.report_html, report), 40u);
  EXPECT_EQ(r.report_html.find("id=\"consistency\""), std::string::npos);
  EXPECT_EQ(attribute(r.report_html, "tip-speed-planned", "data-segments"),
            report["before_after"]["planned"]["extruding_segments"].get<std::size_t>());
  EXPECT_GT(report["singular"]["runs"].get<int>(), 0);
  EXPECT_NE(r.report_html.find("class=\"singular\""), std::string::npos) << "singular runs found by their input lines";
  expect_self_contained(r.report_html);
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace maam
