// maam-plan: curved-layer waypoints in, 5-axis G-code and a plan report out.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "maam/error.hpp"
#include "maam/pipeline.hpp"
#include "maam/version.hpp"
#include "process_heap.hpp"

namespace {

//! A file written as the run goes, under a temporary name until commit() renames it: a run that
//! stops early (an error, a refused output) removes it and leaves nothing that looks finished.
class PartialFile {
 public:
  PartialFile(std::filesystem::path path, const char* what)
      : path_(std::move(path)), partial_(path_.string() + ".partial"), what_(what) {
    out_.open(partial_, std::ios::binary | std::ios::trunc);
    if (!out_) throw maam::InputError(path_.string(), std::string("cannot open the ") + what_ + " file for writing; check the folder exists and is writable");
  }
  ~PartialFile() {
    if (committed_) return;
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
  }
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;

  std::ostream& stream() { return out_; }

  void commit() {
    out_.close();
    if (!out_) throw maam::InputError(path_.string(), std::string("writing the ") + what_ + " file failed (disk full?)");
    std::error_code ec;
    std::filesystem::rename(partial_, path_, ec);
    if (ec) throw maam::InputError(path_.string(), std::string("cannot put the ") + what_ + " file in place: " + ec.message());
    committed_ = true;
  }

 private:
  std::filesystem::path path_, partial_;
  const char* what_;
  std::ofstream out_;
  bool committed_ = false;
};

//! Through a temporary file renamed when complete.
void write_file(const std::filesystem::path& path, const std::string& text, const char* what) {
  PartialFile file(path, what);
  file.stream().write(text.data(), std::streamsize(text.size()));
  file.commit();
}

//! One updating stderr line with the stage and the share done, on a terminal only; cleared at the end.
class ProgressLine {
 public:
  explicit ProgressLine(bool on) : on_(on) {}
  ~ProgressLine() { clear(); }

  void operator()(const char* stage, double share) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    // A redraw costs a write: at most ten a second, and every change of stage.
    if (stage == stage_ && now - last_ < std::chrono::milliseconds(100)) return;
    stage_ = stage;
    last_ = now;
    std::fprintf(stderr, "\rmaam-plan: %s %3.0f%%\033[K", stage, 100.0 * share);
    std::fflush(stderr);
    shown_ = true;
  }

  void clear() {
    if (!shown_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }

 private:
  bool on_;
  bool shown_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

int main(int argc, char** argv) {
  maam::cli::use_huge_page_heap();

  CLI::App app{"Plans curved-layer toolpaths for a 5-axis printer: singularity-aware machine axes, "
               "per-segment feed and extrusion, G-code in the machine's dialect."};
  app.set_version_flag("--version", std::string("maam-plan ") + maam::version());

  maam::PipelineOptions options;
  std::filesystem::path output;
  std::filesystem::path report;
  std::filesystem::path report_html;
  bool no_collision = false;
  bool no_compare = false;
  std::string up_axis = "z";
  double singular_angle = 0.0;
  double target_speed = 0.0;

  app.add_option("--input", options.input, "waypoint folder (<model>/waypoint with N.txt, NS.txt) or a part-frame tool-vector G-code file (.gcode)")->required();
  app.add_option("--machine", options.machine, "machine profile: a bare name from machine_profiles/ or a JSON file")
      ->capture_default_str();
  app.add_option("--output", output, "G-code file to write")->required();
  app.add_option("--report", report, "plan report (JSON) to write");
  app.add_option("--report-html", report_html,
                 "plan report as one self-contained HTML page (summary, tip speed, rotary axes, toolpaths, machine)");
  app.add_flag("--baseline", options.baseline_output, "write the comparison strategy instead of the plan");
  app.add_flag("--no-collision", no_collision, "plan without collision checking (the report says so)");
  app.add_flag("--skip-unavoidable-collisions", options.skip_unavoidable_collisions,
               "leave out (and report) waypoints no orientation variant frees, instead of printing the least-penetrating one");
  app.add_flag("--no-compare", no_compare, "skip planning the comparison strategy for the report");
  bool compare_collisions = false;
  app.add_flag("--compare-collisions", compare_collisions,
               "check the comparison strategy's poses and sweeps too and count those that collide (waypoint "
               "folders; about as much time again as the plan's own checking)");
  app.add_option("--up-axis", up_axis, "the model's up axis; y converts with y' = -z, z' = y")
      ->check(CLI::IsMember({"z", "y"}))
      ->capture_default_str();
  auto* angle_opt = app.add_option("--singular-angle", singular_angle, "singular cone half-angle [deg] (default: profile)");
  auto* speed_opt = app.add_option("--target-speed", target_speed, "planned tip speed [mm/s] (default: profile)");
  app.add_option("--host-settings", options.host_settings,
                 "G-code input: JSON object of the host slicer's settings under Cura's names (machine_width, "
                 "machine_depth, machine_center_is_zero, material_diameter, line_width, layer_height)")
      ->check(CLI::ExistingFile);
  app.add_option("--threads", options.threads, "worker threads, 0 = all cores (output does not depend on it)");
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress line on a terminal");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  options.collision = !no_collision;
  options.compare_baseline = !no_compare;
  options.compare_collisions = compare_collisions;
  options.up_axis = up_axis == "y" ? maam::UpAxis::y : maam::UpAxis::z;
  if (*angle_opt) options.singular_angle_deg = singular_angle;
  if (*speed_opt) options.target_speed_mm_s = target_speed;
  for (int i = 0; i < argc; ++i) options.command_line += (i ? " " : "") + std::string(argv[i]);

  try {
    if (!report.empty() && report == output)
      throw maam::InputError("--report", "names the same file as --output; give the report its own file");
    if (!report_html.empty() && (report_html == output || report_html == report))
      throw maam::InputError("--report-html", "names the same file as --output or --report; give the page its own file");
    options.report_html = !report_html.empty();
    ProgressLine progress(!quiet && isatty(fileno(stderr)));
    options.progress = [&progress](const char* stage, double share) { progress(stage, share); };
    // The G-code goes to its file as it is planned: a large print is never held whole.
    PartialFile gcode(output, "G-code");
    options.gcode_out = &gcode.stream();
    const maam::PipelineResult result = maam::run_pipeline(options);
    progress.clear();
    for (const std::string& w : result.warnings) std::fprintf(stderr, "maam-plan: warning: %s\n", w.c_str());
    gcode.commit();
    if (!report.empty()) write_file(report, result.report_json, "report");
    if (!report_html.empty()) write_file(report_html, result.report_html, "HTML report");
    std::fprintf(stderr, "maam-plan: %zu waypoints read, %zu printed, %zu breaks, %.3f%% of %zu extruding segments outside the tip-speed band\n",
                 result.waypoints_read, result.summary.waypoints_planned, result.summary.breaks.size(),
                 100.0 * result.executed.out_of_band_share(), result.executed.extruding_segments);
  } catch (const maam::InputError& e) {
    std::fprintf(stderr, "maam-plan: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-plan: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
