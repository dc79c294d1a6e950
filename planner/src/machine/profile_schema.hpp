// The machine-profile JSON Schema (draft-07), compiled in from machine_profiles/schema/, and its
// enforcement with valijson.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace maam {

const char* machine_profile_schema_json();

//! One schema error as valijson gives it: where ("<root>", "[kinematics]", "[0]", ...) and what.
struct SchemaViolation {
  std::vector<std::string> context;
  std::string description;
};

//! Every way `profile` breaks the schema (valijson keeps validating after the first error).
std::vector<SchemaViolation> schema_violations(const nlohmann::json& profile);

}  // namespace maam
