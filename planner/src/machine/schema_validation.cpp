// valijson lives in this file alone: GCC 12 reports a false -Wrestrict inside its JSON-pointer
// code, so this one file is built without that warning (planner/CMakeLists.txt).
#include <mutex>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "machine/profile_schema.hpp"

namespace maam {
namespace {

const valijson::Schema& profile_schema() {
  static valijson::Schema schema;
  static std::once_flag parsed;
  std::call_once(parsed, [] {
    const nlohmann::json document = nlohmann::json::parse(machine_profile_schema_json());
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::NlohmannJsonAdapter adapter(document);
    parser.populateSchema(adapter, schema);
  });
  return schema;
}

}  // namespace

std::vector<SchemaViolation> schema_violations(const nlohmann::json& profile) {
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(profile);
  validator.validate(profile_schema(), adapter, &results);
  std::vector<SchemaViolation> out;
  valijson::ValidationResults::Error error;
  while (results.popError(error)) out.push_back({error.context, error.description});
  return out;
}

}  // namespace maam
