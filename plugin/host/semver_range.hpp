// How the engine judges a handshake's slot_version_range: comparator sets as its semver library
// reads them, prereleases included. '^', '~' and '*' make that library loop forever, which the
// emulator reports instead of reproducing.
#pragma once

#include <optional>
#include <string>

namespace maam::host {

enum class RangeVerdict { matches, does_not_match, engine_hangs, unparsable };

const char* to_string(RangeVerdict v);

//! `version` like "0.1.0-alpha"; `range` like ">=0.0.1 <0.2.0" (space = and, "||" = or).
RangeVerdict check_range(const std::string& version, const std::string& range);

}  // namespace maam::host
