// The program version written into G-code headers and reports.
#pragma once

namespace maam {

const char* version();

}  // namespace maam
