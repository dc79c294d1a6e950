// The whole job as the command line and the plugin run it: read, derive thickness, plan, write
// G-code, re-read it as the firmware would, and report. Front ends stay thin around this.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/io/waypoint_reader.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/planner.hpp"
#include "maam/toolpath_gcode_converter.hpp"

namespace maam {

struct PipelineOptions {
  std::filesystem::path input;            //!< a waypoint folder
  std::string machine = "reference_platform_bc";  //!< profile name or path
  UpAxis up_axis = UpAxis::z;
  bool collision = true;                  //!< collision checking requested
  //! A waypoint whose every orientation variant collides is left out (and reported) instead of
  //! printed with the least-penetrating variant.
  bool skip_unavoidable_collisions = false;
  //! With collision checking: travels between paths checked and re-routed where they collide;
  //! false leaves the profile's travels unchecked.
  bool check_travels = true;
  bool baseline_output = false;           //!< write the comparison strategy instead of the plan
  bool compare_baseline = true;           //!< also plan the comparison strategy for the report
  //! With collision checking and the comparison: its poses and sweeps checked and counted too
  //! (costs about as much again as the plan's own checking, and runs after the plan).
  bool compare_collisions = false;
  std::optional<double> singular_angle_deg;  //!< overrides the profile
  std::optional<double> target_speed_mm_s;   //!< overrides the profile
  unsigned threads = 0;                   //!< 0: all cores; output does not depend on it
  //! G-code input only: a JSON object of the host slicer's settings under Cura's names (the
  //! values the plugin receives), for the text's bed frame, filament and bead sizes.
  std::filesystem::path host_settings;
  std::string command_line;               //!< echoed in the G-code header and the report
  //! Also build the HTML plan report (PipelineResult::report_html); the written G-code is then
  //! re-read keeping its segments, for the figures.
  bool report_html = false;
  //! Called on the calling thread as the run goes: the stage ("reading", "thickness", "collision
  //! set-up", "planning", and "checking" for G-code input; a waypoint folder's plan is written and
  //! re-read while it is planned) and the share of it done, 0 to 1. For progress displays only:
  //! nothing else depends on it.
  std::function<void(const char* stage, double share)> progress;
  //! Set: the G-code is written there as it is planned (PipelineResult::gcode stays empty); a run
  //! that throws leaves it unfinished, so write to a temporary file and rename it when done.
  std::ostream* gcode_out = nullptr;
};

struct PipelineResult {
  std::string gcode;
  std::string report_json;
  std::string report_html;                //!< when PipelineOptions::report_html
  ExecutionStats executed;                //!< the written G-code, re-read
  std::optional<ExecutionStats> baseline; //!< the comparison strategy, re-read
  PlanSummary summary;
  std::size_t waypoints_read = 0;
  std::vector<std::string> warnings;      //!< about the input, also in the report
};

//! The profile's planner settings with the options' overrides; InputError names a bad option.
PlannerSettings planner_settings(const PipelineOptions& options, const MachineProfile& profile);

//! Throws InputError for input or options it cannot use.
PipelineResult run_pipeline(const PipelineOptions& options);

//! maam-plan --input FILE.gcode: the whole file as one chunk, plus a report. Exposed so the
//! command line and the tests run exactly what the plugin runs.
struct ToolpathGcodeRun {
  std::string gcode;
  std::string report_json;
  ConverterReport report;
};
//! `progress`, when given, gets the share of the text planned after each unit.
ToolpathGcodeRun convert_toolpath_gcode_file(const std::string& text, const MachineProfile& profile,
                                             const PlannerSettings& settings, const std::string& source_name,
                                             std::optional<CollisionMeshes> collision = std::nullopt,
                                             const std::function<void(double share)>& progress = {},
                                             const HostSettings& host = {});

//! A conversion run elsewhere (the plugin's chunks of one slice): what it wrote and its report.
struct ConvertedGcode {
  std::string gcode;
  ConverterReport report;                 //!< printed_ends kept, for the page's places
};
struct ToolpathGcodeReportContext {
  const MachineProfile* profile = nullptr;  //!< the machine; re-reads use it (the plugin: its converter's)
  PlannerSettings settings;
  HostSettings host;
  std::string source_name;                //!< the report's input file, or the slice's engine uuid
  bool source_is_slice = false;           //!< source_name names a slice (the plugin's), not a file
  std::string program = "maam-plan";
  std::string command_line;
  bool html = true;
};
struct ToolpathGcodeReport {
  std::string json;
  std::string html;                       //!< when the context asks for it
};
//! The report maam-plan --input writes, for a conversion done elsewhere: the written G-code
//! re-read, the JSON and the page from the same values; `baseline`, the comparison strategy's run
//! over the same text, for the before/after figures.
ToolpathGcodeReport report_toolpath_gcode(ConvertedGcode planned, std::optional<ConvertedGcode> baseline,
                                          const ToolpathGcodeReportContext& context);

//! A JSON object of host settings (text, number or true/false values) as the slicer's text
//! values; InputError names the file and what is wrong.
std::map<std::string, std::string> load_host_settings_file(const std::filesystem::path& file);

//! run_pipeline's branch for a G-code file input (maam-plan --input FILE.gcode).
PipelineResult run_toolpath_gcode_pipeline(const PipelineOptions& options);

}  // namespace maam
