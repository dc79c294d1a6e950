#include "slice_session.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>

#include <fmt/format.h>

#include "maam/error.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/pipeline.hpp"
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

bool valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
    i += n;
  }
  return true;
}

}  // namespace

void SliceSession::set_settings(PluginSettings settings) {
  settings_ = std::move(settings);
  converter_.reset();  // a new broadcast starts the slice afresh
  profile_.reset();
  slice_input_.clear();
  slice_output_.clear();
  report_done_ = false;
  failure_.clear();
  failure_noted_ = false;
  settings_noted_ = false;
}

bool SliceSession::ensure_converter(std::string& notes) {
  if (converter_) return true;
  if (!failure_.empty()) return false;
  try {
    std::filesystem::path file;
    const std::filesystem::path& dir = options_.profiles_dir;
    if (!settings_.profile_file.empty()) file = settings_.profile_file;
    else if (!dir.empty() && std::filesystem::exists(dir / (settings_.machine + ".json")))
      file = dir / (settings_.machine + ".json");
    else file = resolve_machine_profile(settings_.machine);
    MachineProfile profile = load_machine_profile(file);
    PlannerSettings planner = PlannerSettings::from_profile(profile);
    if (settings_.singular_angle_deg) planner.singular_angle_rad = deg_to_rad(*settings_.singular_angle_deg);
    // The profile loader has read both meshes already: loading them again only fails if they vanished.
    std::optional<CollisionMeshes> meshes;
    if (settings_.collision) meshes = load_collision_meshes(profile);
    if (!settings_.report_folder.empty()) profile_ = profile;
    converter_.emplace(std::move(profile), planner, std::move(meshes), settings_.host);
    converter_->keep_printed_ends(!settings_.report_folder.empty());
    if (options_.debug_log)
      converter_->set_progress([this](std::size_t bytes_done) {
        const ConverterReport& r = converter_->report();
        std::fprintf(stderr, "maam-plugin: debug: slice %s: layer %ld planned (%zu bytes of the chunk; %zu waypoints, "
                     "%zu breaks, %.2f s planning so far)\n", slice_id_.c_str(), converter_->layer(), bytes_done,
                     r.waypoints, r.breaks, r.plan_s);
      });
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

double SliceSession::budget_s(std::optional<double> caller_waits_s) const {
  // Writing the answer and sending it back take time too: leave the caller a fifth of its wait.
  if (caller_waits_s) return std::max(0.0, std::min(options_.call_budget_s, 0.8 * *caller_waits_s));
  return options_.call_budget_s;
}

Answer SliceSession::postprocess(std::string_view chunk, std::size_t answer_limit, std::optional<double> caller_waits_s) {
  const double budget = budget_s(caller_waits_s);
  // The engine calls with a 5-minute deadline; a caller that waits less bounds the budget itself.
  const std::string deadline_name = caller_waits_s && 0.8 * *caller_waits_s < options_.call_budget_s
                                        ? fmt::format("the caller's call deadline, {:.1f} s away", *caller_waits_s)
                                        : std::string("the engine's 5-minute call deadline");
  Answer a = answer(chunk, answer_limit, budget, deadline_name);
  if (a.ok && !valid_utf8(a.gcode)) {
    // The answer is a protobuf string: invalid UTF-8 would fail it on the way out, a non-OK status.
    std::fprintf(stderr, "maam-plugin: an answer that is not valid UTF-8: chunk returned unchanged\n");
    if (converter_) converter_->forget_pose();
    a.gcode = "; maam: the answer would not be valid text: this chunk is returned unchanged (part frame)\n" + std::string(chunk);
    if (a.gcode.size() > answer_limit) a.gcode.assign(chunk);
  }
  if (!a.ok || !settings_.enable || settings_.report_folder.empty() || report_done_) return a;
  slice_input_.append(chunk);
  slice_output_.append(a.gcode);
  if (converter_ && converter_->host_end_seen()) {
    std::string comment;
    write_report_page(comment, deadline_in(budget));
    if (a.gcode.size() + comment.size() <= answer_limit) a.gcode += comment;
  }
  return a;
}

Answer SliceSession::answer(std::string_view chunk, std::size_t answer_limit, double call_budget_s,
                            const std::string& deadline_name) {
  const Deadline deadline = deadline_in(call_budget_s);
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
    std::fprintf(stderr, "maam-plugin: chunk returned unchanged: %s (%.0f s a call)\n", e.what(), call_budget_s);
    fits_or_fail(fmt::format("; maam: this chunk is returned unchanged (part frame): planning it would outlast {} "
                             "({}; the plugin's budget is {:.0f} s a call)\n",
                             deadline_name, one_line(e.what()), call_budget_s) +
                 std::string(chunk));
    return a;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-plugin: chunk returned unchanged: %s\n", e.what());
    converter_->forget_pose();
    fits_or_fail(fmt::format("; maam: this chunk could not be planned ({}): returned unchanged\n", one_line(e.what())) +
                 std::string(chunk));
    return a;
  }
  if (const OutputCheck check = check_output_gcode(out, converter_->profile()); !check.ok()) {
    std::fprintf(stderr, "maam-plugin: chunk returned unchanged: its machine-axis G-code fails the last check: %s\n",
                 check.summary().c_str());
    converter_->forget_pose();
    fits_or_fail("; maam: this chunk is returned unchanged (part frame): its machine-axis G-code failed the last "
                 "check (" + one_line(check.summary()) + ")\n" + std::string(chunk));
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

void SliceSession::write_report_page(std::string& out, Deadline deadline) {
  report_done_ = true;
  // No job name reaches the plugin: the time and the engine's uuid make the name unique and sortable.
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
  const std::string id = slice_id_.substr(0, 8);
  const std::filesystem::path file =
      std::filesystem::path(settings_.report_folder) / fmt::format("{}-{}-maam.html", stamp, id.empty() ? "slice" : id);
  const std::filesystem::path partial = file.string() + ".partial";
  try {
    // The comparison strategy over the same text, unchecked as for maam-plan; its page loses only
    // the before/after figures when the budget is short.
    std::optional<ConvertedGcode> baseline;
    try {
      PlannerSettings b = converter_->settings();
      b.strategy = Strategy::baseline;
      ToolpathGcodeConverter other(*profile_, b, std::nullopt, settings_.host);
      ConvertedGcode run;
      run.gcode = other.convert(slice_input_, deadline);
      run.report = other.report();
      baseline = std::move(run);
    } catch (const BudgetExceeded& e) {
      out += "; maam: the plan report has no comparison strategy: " + one_line(e.what()) + "\n";
    }
    ToolpathGcodeReportContext context;
    context.profile = &converter_->profile();
    context.settings = converter_->settings();
    context.host = settings_.host;
    context.source_name = slice_id_.empty() ? std::string("(no engine uuid)") : slice_id_;
    context.source_is_slice = true;
    context.program = "maam-plugin";
    const ToolpathGcodeReport page = report_toolpath_gcode({std::move(slice_output_), converter_->report()},
                                                          std::move(baseline), context);
    std::filesystem::create_directories(file.parent_path());
    {
      std::ofstream f(partial, std::ios::binary | std::ios::trunc);
      f << page.html;
      f.close();
      if (!f) throw std::runtime_error("cannot write " + partial.string());
    }
    std::filesystem::rename(partial, file);  // never a half-written page under the final name
    out += "; maam: plan report written to " + one_line(file.string()) + "\n";
    std::fprintf(stderr, "maam-plugin: slice %s: plan report written to %s\n", slice_id_.c_str(), file.c_str());
  } catch (const std::exception& e) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    out += "; maam: warning: the plan report could not be written to " + one_line(file.string()) + ": " +
           one_line(e.what()) + "\n";
    std::fprintf(stderr, "maam-plugin: warning: slice %s: the plan report could not be written: %s\n",
                 slice_id_.c_str(), e.what());
  }
  slice_input_ = std::string();
  slice_output_ = std::string();
}

std::shared_ptr<SliceSession> SliceStore::get(const std::string& uuid) {
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    // A session in use is never dropped: its caller holds it.
    if (it->first != uuid && it->second.use_count() == 1 && now - it->second->last_used > idle_timeout_)
      it = sessions_.erase(it);
    else ++it;
  }
  // Slices left unfinished (a cancelled slice sends nothing more): the oldest idle ones go first.
  for (std::size_t idle = kMaxIdleSessions + 1; idle > kMaxIdleSessions;) {
    idle = 0;
    auto oldest = sessions_.end();
    for (auto it = sessions_.begin(); it != sessions_.end(); ++it)
      if (it->first != uuid && it->second.use_count() == 1) {
        ++idle;
        if (oldest == sessions_.end() || it->second->last_used < oldest->second->last_used) oldest = it;
      }
    if (idle > kMaxIdleSessions) sessions_.erase(oldest);
  }
  auto& s = sessions_[uuid];
  if (!s) s = std::make_shared<SliceSession>(options_, uuid);
  s->last_used = now;
  return s;
}

void SliceStore::drop(const std::string& uuid) {
  std::lock_guard lock(mutex_);
  sessions_.erase(uuid);  // a caller still holding it finishes with its own reference
}

std::size_t SliceStore::size() {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

}  // namespace maam::plugin
