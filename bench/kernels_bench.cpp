// Kernel benchmarks (Google Benchmark): the per-waypoint work of the planner.
//   build/maam-bench-kernels [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "maam/fixtures/sample_shapes.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/candidate_graph.hpp"
#include "maam/plan/planner.hpp"
#include "maam/plan/singularity.hpp"

namespace {

const maam::KinematicChain& reference_chain() {
  static const maam::KinematicChain chain =
      maam::load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json").chain();
  return chain;
}

std::vector<maam::Vec3> random_orientations(std::size_t n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<maam::Vec3> out;
  while (out.size() < n) {
    const maam::Vec3 v(u(rng), u(rng), std::abs(u(rng)) + 0.2);
    out.push_back(v.normalized());
  }
  return out;
}

void BM_InverseOrientation(benchmark::State& state) {
  const auto& chain = reference_chain();
  const auto n = random_orientations(4096);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(chain.inverse_orientation(n[i++ & 4095]));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_InverseOrientation);

void BM_LinearFor(benchmark::State& state) {
  const auto& chain = reference_chain();
  const maam::Vec3 p(3.0, -7.0, 12.0);
  double b = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(chain.linear_for(p, {b, 0.3}, maam::Vec3::Zero()));
    b += 1e-3;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LinearFor);

void BM_ShortestPath(benchmark::State& state) {
  const auto columns_count = std::size_t(state.range(0));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  std::vector<maam::CandidateColumn> columns(columns_count);
  for (auto& column : columns) {
    column.resize(2);
    for (auto& node : column) node.rotary_rad = {angle(rng), angle(rng)};
  }
  for (auto _ : state) benchmark::DoNotOptimize(maam::shortest_path(columns, {0.0, 0.0}, {false, true}));
  state.SetItemsProcessed(state.iterations() * std::int64_t(columns_count));
}
BENCHMARK(BM_ShortestPath)->Arg(1000)->Arg(100000);

void BM_SingularRuns(benchmark::State& state) {
  const auto& chain = reference_chain();
  std::vector<maam::Vec3> path;
  for (int i = 0; i < 2000; ++i) {
    const double t = maam::deg_to_rad(20.0 - 0.02 * i);  // over the pole and down the other side
    path.emplace_back(std::sin(t), 0.01 * std::cos(0.1 * i), std::cos(t));
  }
  for (auto _ : state) {
    std::vector<maam::Vec3> n = path;
    benchmark::DoNotOptimize(maam::process_singular_runs(n, chain, maam::deg_to_rad(6.0), 0.0));
  }
  state.SetItemsProcessed(state.iterations() * 2000);
}
BENCHMARK(BM_SingularRuns);

}  // namespace

//! The re-reader over the G-code of a long helical print (the report's "re-read" stage).
void BM_ExecuteGcode(benchmark::State& state) {
  static const maam::MachineProfile profile =
      maam::load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
  const int lines = int(state.range(0));
  std::string gcode = "G90\nM83\nG94\n";
  char line[160];
  for (int i = 0; i < lines; ++i) {
    const double a = 1e-3 * i;
    const int n = std::snprintf(line, sizeof line, "G1 X%.4f Y%.4f Z%.4f B%.4f C%.4f E0.01234 F1200.000\n",
                                20 * std::cos(a), 20 * std::sin(a), 30.0 + 1e-4 * i, 10 * std::sin(a), 57.3 * a);
    gcode.append(line, std::size_t(n));
  }
  for (auto _ : state) {
    std::istringstream in(gcode);
    benchmark::DoNotOptimize(maam::execute_gcode(in, profile));
  }
  state.SetItemsProcessed(state.iterations() * lines);
}
BENCHMARK(BM_ExecuteGcode)->Arg(300000)->Unit(benchmark::kMillisecond);

//! The writer over the planned dome sample (the report's "write" stage), into a file as in real use.
void BM_WriteGcode(benchmark::State& state) {
  static const maam::MachineProfile profile =
      maam::load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
  maam::SampleModel model = maam::make_dome({});
  for (maam::Layer& layer : model.job.layers)
    for (maam::Toolpath& p : layer.toolpaths)
      for (maam::Waypoint& w : p.waypoints) w.thickness_mm = 0.4;
  const maam::MachineTrajectory trajectory =
      maam::plan(model.job, profile, maam::PlannerSettings::from_profile(profile)).trajectory;
  std::size_t segments = 0;
  for (auto _ : state) {
    std::ofstream out("/dev/null", std::ios::binary);
    segments = maam::write_gcode(out, trajectory, profile, {}).extruding_segments;
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * segments));
}
BENCHMARK(BM_WriteGcode)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
