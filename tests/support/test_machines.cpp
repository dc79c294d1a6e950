#include "test_machines.hpp"

namespace maam::test {

MachineProfile reference_machine(Dialect dialect) {
  MachineProfile m;
  m.name = "reference";
  m.linear[0] = {'X', -300, 300, 133.33, 1000};
  m.linear[1] = {'Y', -300, 300, 100.0, 1000};
  m.linear[2] = {'Z', -300, 300, 100.0, 1000};
  m.rotary[0].letter = 'B';
  m.rotary[0].direction = Vec3::UnitY();
  m.rotary[0].min_rad = deg_to_rad(-100);
  m.rotary[0].max_rad = deg_to_rad(100);
  m.rotary[0].max_speed_rad_s = deg_to_rad(50);
  m.rotary[1].letter = 'C';
  m.rotary[1].direction = Vec3::UnitZ();
  m.rotary[1].continuous = true;
  m.rotary[1].max_speed_rad_s = deg_to_rad(50);
  m.part_origin_mm = Vec3(0, 0, 40.5);
  m.tools = {Tool{"model", Vec3::Zero(), 30.0}, Tool{"support", Vec3(40, 0, 0), 30.0}};  // the shipped idle lift
  m.dialect = dialect;
  return m;
}

KinematicChain reference_chain() { return reference_machine().chain(); }

}  // namespace maam::test
