#include "slice_session.hpp"

#include <cstdio>

#include <fmt/format.h>

#include "maam/error.hpp"
#include "maam/version.hpp"

namespace maam::plugin {
namespace {

//! A message as one comment line: a newline inside would start a G-code line.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

//! The engine's file header as it sends it on its own: comment lines only, opening with its flavor.
bool is_engine_header(std::string_view chunk) {
  if (!chunk.starts_with(";FLAVOR:") && !chunk.starts_with(";START_OF_HEADER")) return false;
  for (std::size_t p = 0; p < chunk.size();) {
    if (chunk[p] != ';' && chunk[p] != '\n' && chunk[p] != '\r') return false;
    const std::size_t nl = chunk.find('\n', p);
    if (nl == std::string_view::npos) break;
    p = nl + 1;
  }
  return true;
}

}  // namespace

void SliceSession::set_settings(PluginSettings settings) {
  settings_ = std::move(settings);
  converter_.reset();  // a new broadcast starts the slice afresh
  failure_.clear();
  failure_noted_ = false;
  settings_noted_ = false;
}

bool SliceSession::ensure_converter(std::string& notes) {
  if (converter_) return true;
  if (!failure_.empty()) return false;
  try {
    std::filesystem::path file;
    if (!settings_.profile_file.empty()) file = settings_.profile_file;
    else if (!profiles_dir_.empty() && std::filesystem::exists(profiles_dir_ / (settings_.machine + ".json")))
      file = profiles_dir_ / (settings_.machine + ".json");
    else file = resolve_machine_profile(settings_.machine);
    MachineProfile profile = load_machine_profile(file);
    PlannerSettings planner = PlannerSettings::from_profile(profile);
    if (settings_.singular_angle_deg) planner.singular_angle_rad = deg_to_rad(*settings_.singular_angle_deg);
    // The profile loader has read both meshes already: loading them again only fails if they vanished.
    std::optional<CollisionMeshes> meshes;
    if (settings_.collision) meshes = load_collision_meshes(profile);
    converter_.emplace(std::move(profile), planner, std::move(meshes), settings_.host);
    if (!settings_noted_) {
      settings_noted_ = true;
      for (const std::string& p : settings_.problems) notes += "; maam: setting: " + one_line(p) + "\n";
    }
    return true;
  } catch (const std::exception& e) {
    failure_ = one_line(e.what());
    std::fprintf(stderr, "maam-plugin: 5-axis planning off for this slice: %s\n", failure_.c_str());
    return false;
  }
}

Answer SliceSession::postprocess(std::string_view chunk, std::size_t answer_limit) {
  const Deadline deadline = deadline_in(call_budget_s_);
  Answer a;
  auto fits_or_fail = [&](std::string text) {
    if (text.size() <= answer_limit) {
      a.gcode = std::move(text);
      return;
    }
    if (chunk.size() <= answer_limit) {
      a.gcode.assign(chunk);  // without the comment: nothing else fits
      return;
    }
    a.ok = false;
    a.error = fmt::format("a chunk of {} bytes cannot be answered within the engine's {} byte receive limit; "
                          "send the G-code in smaller chunks (one per layer)", chunk.size(), kEngineReceiveLimit);
  };
  if (!settings_.enable) {
    fits_or_fail(std::string(chunk));  // checkbox off: byte-identical
    return a;
  }
  std::string notes;
  if (!ensure_converter(notes)) {
    std::string text;
    if (!failure_noted_ && !chunk.empty()) {
      failure_noted_ = true;
      text = "; maam: 5-axis planning off, G-code unchanged: " + failure_ + "\n";
    }
    text.append(chunk);
    fits_or_fail(std::move(text));
    return a;
  }
  std::string out;
  try {
    out = notes + converter_->convert(chunk, deadline);
  } catch (const BudgetExceeded& e) {
    std::fprintf(stderr, "maam-plugin: chunk returned unchanged: %s (%.0f s a call)\n", e.what(), call_budget_s_);
    fits_or_fail(fmt::format("; maam: this chunk is returned unchanged (part frame): planning it would outlast the "
                             "engine's 5-minute call deadline ({}; the plugin's budget is {:.0f} s a call)\n",
                             one_line(e.what()), call_budget_s_) +
                 std::string(chunk));
    return a;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-plugin: chunk returned unchanged: %s\n", e.what());
    converter_->forget_pose();
    fits_or_fail(fmt::format("; maam: this chunk could not be planned ({}): returned unchanged\n", one_line(e.what())) +
                 std::string(chunk));
    return a;
  }
  if (is_engine_header(chunk)) annotate_header(out);
  if (out.size() > answer_limit) {
    std::fprintf(stderr, "maam-plugin: a %zu byte answer would exceed the engine's receive limit: chunk returned unchanged\n",
                 out.size());
    converter_->forget_pose();  // the machine runs what we return, not what we planned
    fits_or_fail(fmt::format("; maam: the machine-axis answer ({} bytes) would exceed the engine's {} byte receive "
                             "limit: this chunk is returned unchanged (part frame)\n",
                             out.size(), kEngineReceiveLimit) +
                 std::string(chunk));
    return a;
  }
  a.gcode = std::move(out);
  return a;
}

void SliceSession::annotate_header(std::string& out) const {
  // The file's first comment of ours: it names the profile and the collision setting too.
  std::string line = fmt::format("; maam {} (profile {}, collision checking {}): ", version(), converter_->profile().name,
                                 converter_->report().collision ? "on" : "off");
  const ConverterReport& r = converter_->report();
  if (converter_->layer() < 0)
    line += "planned print time at the end of the file (this header came before any layer was planned)\n";
  else if (r.host_layer_count && converter_->layer() + 1 == *r.host_layer_count)
    line += fmt::format("planned print time {:.0f} s for the {} layers (the end code follows: the file's total is in "
                        "its last lines)\n", r.planned_time_s, *r.host_layer_count);
  else
    line += fmt::format("planned print time so far {:.0f} s, layers 0 to {} (the rest follows: the file's total is in "
                        "its last lines)\n", r.planned_time_s, converter_->layer());
  // After the engine's own estimate, else at the header's end.
  std::size_t at = std::string::npos;
  for (const char* key : {";TIME:", ";PRINT.TIME:"}) {
    const std::size_t p = out.find(key);
    if (p != std::string::npos && (p == 0 || out[p - 1] == '\n')) {
      at = out.find('\n', p);
      break;
    }
  }
  if (at == std::string::npos) {
    if (!out.empty() && out.back() != '\n') out += '\n';
    out += line;
  } else {
    out.insert(at + 1, line);
  }
}

std::shared_ptr<SliceSession> SliceStore::get(const std::string& uuid) {
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    // A session in use is never dropped: its caller holds it.
    if (it->first != uuid && it.operator*().second.use_count() == 1 && now - it->second->last_used > idle_timeout_)
      it = sessions_.erase(it);
    else ++it;
  }
  auto& s = sessions_[uuid];
  if (!s) s = std::make_shared<SliceSession>(profiles_dir_, call_budget_s_);
  s->last_used = now;
  return s;
}

std::size_t SliceStore::size() {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

}  // namespace maam::plugin
