// Machines built in code for tests that must not depend on the shipped profile files.
#pragma once

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam::test {

//! The reference machine (configuration III B/C) with the dataset's limits, in the given dialect:
//! machine XYZ = Ry(B) Rz(C) (p + (0, 0, 40.5)); tools at (0, 0, 0) and (40, 0, 0).
MachineProfile reference_machine(Dialect dialect = Dialect::rs274);

//! Its kinematic chain alone.
KinematicChain reference_chain();

}  // namespace maam::test
