#include "dome_plans.hpp"

#include <sstream>

#include "maam/fixtures/sample_shapes.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/plan/planner.hpp"

namespace maam::test {

MachineProfile shipped_profile(const std::string& name) {
  return load_machine_profile(std::string(MAAM_SOURCE_DIR) + "/machine_profiles/" + name + ".json");
}

WrittenPlan plan_and_write_dome(const std::string& machine, int layers, const std::vector<std::string>& header) {
  return plan_and_write_dome(shipped_profile(machine), layers, header);
}

WrittenPlan plan_and_write_dome(const MachineProfile& profile, int layers, const std::vector<std::string>& header) {
  WrittenPlan w;
  w.profile = profile;
  DomeOptions dome;
  dome.layers = layers;
  SampleModel model = make_dome(dome);
  for (Layer& layer : model.job.layers)
    for (Toolpath& p : layer.toolpaths)
      for (Waypoint& wp : p.waypoints) wp.thickness_mm = 0.4;  // the fixture leaves it to the reader
  w.trajectory = plan(model.job, w.profile, PlannerSettings::from_profile(w.profile)).trajectory;
  std::ostringstream out;
  write_gcode(out, w.trajectory, w.profile, header);
  w.gcode = out.str();
  return w;
}

}  // namespace maam::test
