// Re-checks written G-code for collisions with the brute-force checker, from the text alone.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "maam/fixtures/sample_shapes.hpp"
#include "maam/pipeline.hpp"

namespace maam::test {

//! One of the analytic collision fixtures (maam/fixtures/collision_fixtures.hpp), for parameterised tests.
struct CollisionFixtureCase {
  const char* name;
  SampleModel (*make)();
};
void PrintTo(const CollisionFixtureCase& f, std::ostream* os);
//! Every fixture with its default parameters.
std::vector<CollisionFixtureCase> collision_fixture_cases();

struct CollisionRecheck {
  std::size_t poses = 0;                  //!< extruding move ends checked
  std::size_t colliding_poses = 0;
  std::size_t edges = 0;                  //!< extruding moves checked as sweeps from the pose before
  std::size_t colliding_edges = 0;
  std::size_t first_colliding_line = 0;
  std::size_t unmatched = 0;              //!< move ends that match no input waypoint
  //! Moves that do not extrude (lifts, rises, crossings, descents), from the second move of the file
  //! on (the first leaves the start code's pose), checked as sweeps with the tool then active
  //! against the material printed before the next extruding move.
  std::size_t travel_moves = 0;
  std::size_t colliding_travel_moves = 0;
  std::size_t first_colliding_travel_line = 0;
};

//! The input read as the pipeline reads it (waypoints, then thickness from the layer surfaces).
PrintJob read_job(const PipelineOptions& options, const MachineProfile& profile);

//! Re-reads the input as the pipeline does (waypoints, thickness), takes the machine axes of each
//! extruding move from the G-code words, and checks every `stride`-th move's end pose and sweep,
//! and every `stride`-th travel move's sweep, with the brute-force exact checker against the
//! material printed before it.
CollisionRecheck recheck_collisions(const PipelineOptions& options, const std::string& gcode, std::size_t stride = 1);

//! The same against a given job (print order = waypoint ids) on a given machine.
CollisionRecheck recheck_collisions(const PrintJob& job, const MachineProfile& profile, const std::string& gcode,
                                    std::size_t stride = 1);

}  // namespace maam::test
