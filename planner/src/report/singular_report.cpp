#include "report/singular_report.hpp"

namespace maam {

nlohmann::ordered_json singular_json(std::size_t singular_waypoints, std::size_t rate_shaped_waypoints,
                                     const std::vector<SingularRunRecord>& runs,
                                     const std::function<nlohmann::ordered_json(std::size_t layer)>& layer,
                                     const char* first_name, const char* last_name) {
  using json = nlohmann::ordered_json;
  json by_kind = json::object();
  for (auto kind : {SingularRunKind::start, SingularRunKind::end, SingularRunKind::whole_toolpath,
                    SingularRunKind::minor_arc, SingularRunKind::flip})
    by_kind[to_string(kind)] = 0;
  for (const SingularRunRecord& r : runs) by_kind[to_string(r.kind)] = by_kind[to_string(r.kind)].get<int>() + 1;
  json list = json::array();  // compact rows
  for (const SingularRunRecord& r : runs) list.push_back({layer(r.layer), r.first_id, r.last_id, to_string(r.kind)});
  return {{"waypoints", singular_waypoints},
          {"rate_shaped_waypoints", rate_shaped_waypoints},
          {"runs", runs.size()},
          {"by_kind", by_kind},
          {"list_columns", {"layer", first_name, last_name, "kind"}},
          {"list", list}};
}

}  // namespace maam
