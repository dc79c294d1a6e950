// The reference models the whole-process benchmarks run, and the timed runs over them.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "maam/pipeline.hpp"

namespace maam::bench {

struct ReferenceModel {
  const char* name;
  UpAxis up;
};

inline constexpr ReferenceModel kReferenceModels[] = {{"simple_curve", UpAxis::z}, {"model_1", UpAxis::z},
                                                      {"model_2", UpAxis::z},      {"freeform", UpAxis::z},
                                                      {"bunnyHead", UpAxis::y}};

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

//! Runs the pipeline `repeat` times on each model found under `models_dir` (an absent one is
//! skipped with a message naming `program`). `configure` sets the options beyond input and up axis;
//! `after_run` is timed with the run (writing its output, say); `done` gets the median wall time
//! and the last run's report.
inline void run_reference_models(const std::string& models_dir, int repeat, const char* program,
                                 const std::function<void(PipelineOptions&)>& configure,
                                 const std::function<void(const ReferenceModel&, const PipelineResult&)>& after_run,
                                 const std::function<void(const ReferenceModel&, double, const nlohmann::json&)>& done) {
  for (const ReferenceModel& m : kReferenceModels) {
    const std::filesystem::path input = std::filesystem::path(models_dir) / m.name / "waypoint";
    if (!std::filesystem::is_directory(input)) {
      std::fprintf(stderr, "%s: %s not found; skipping %s\n", program, input.string().c_str(), m.name);
      continue;
    }
    std::vector<double> wall;
    nlohmann::json report;
    for (int i = 0; i < repeat; ++i) {
      PipelineOptions o;
      configure(o);
      o.input = input;
      o.up_axis = m.up;
      const auto t0 = std::chrono::steady_clock::now();
      const PipelineResult r = run_pipeline(o);
      if (after_run) after_run(m, r);
      wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      report = nlohmann::json::parse(r.report_json);
    }
    done(m, median(wall), report);
  }
}

}  // namespace maam::bench
