#include "maam/version.hpp"

namespace maam {

const char* version() { return MAAM_VERSION; }

}  // namespace maam
