// Per-slice state: the settings one engine broadcast and the converter that carries the earlier
// chunks' state. Keyed by the engine's `cura-engine-uuid`; dropped after an idle timeout because
// no call says that a slice is over.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "maam/toolpath_gcode_converter.hpp"
#include "plugin_settings.hpp"

namespace maam::plugin {

//! The engine gives up on a call after 5 minutes and aborts the slice; the plugin answers before.
constexpr double kDefaultCallBudgetS = 240.0;

//! The most the engine receives in one answer (gRPC's default), less the message's own framing.
constexpr std::size_t kEngineReceiveLimit = std::size_t(4) << 20;
constexpr std::size_t kAnswerLimit = kEngineReceiveLimit - 16;

struct Answer {
  std::string gcode;
  bool ok = true;                         //!< false: the chunk cannot be answered at all
  std::string error;                      //!< why, for the error status
};

struct SessionOptions {
  std::filesystem::path profiles_dir;     //!< where maam_machine names are looked up first
  double call_budget_s = kDefaultCallBudgetS;  //!< planning time per call; past it the chunk goes back unchanged
  bool debug_log = false;                 //!< a stderr line per planning unit
};

class SliceSession {
 public:
  //! `slice_id`: the engine's uuid, for log lines and the report page's name.
  explicit SliceSession(SessionOptions options, std::string slice_id = {})
      : options_(std::move(options)), slice_id_(std::move(slice_id)) {}

  void set_settings(PluginSettings settings);
  //! One postprocess call. Never throws; recoverable problems become comments. `caller_waits_s`:
  //! how long the caller waits for the answer (its call deadline), when it says; planning then
  //! stops well before it.
  Answer postprocess(std::string_view chunk, std::size_t answer_limit = kAnswerLimit,
                     std::optional<double> caller_waits_s = std::nullopt);

  //! Cura's last line has been answered: nothing of this slice is left to come.
  bool complete() const { return converter_ && converter_->host_end_seen(); }

  std::mutex mutex;                       //!< calls of one slice are sequential; this keeps them so
  std::chrono::steady_clock::time_point last_used = std::chrono::steady_clock::now();

 private:
  //! `deadline`: what the budget keeps the call within, for the note of a chunk returned unchanged.
  Answer answer(std::string_view chunk, std::size_t answer_limit, double budget_s, const std::string& deadline);
  //! The planning budget of a call: the plugin's own, within the caller's deadline.
  double budget_s(std::optional<double> caller_waits_s) const;
  bool ensure_converter(std::string& notes);
  //! The slice is complete (its last line converted): the plan report page into the settings'
  //! folder, and a comment saying where it went or why it could not be written.
  void write_report_page(std::string& out, Deadline deadline);
  //! The engine's header, sent on its own (the released engine sends it after its last layer,
  //! before the end code; the main branch first): the time planned so far after its time line.
  void annotate_header(std::string& out) const;

  SessionOptions options_;
  std::string slice_id_;
  PluginSettings settings_;
  std::optional<MachineProfile> profile_;  //!< as loaded, for the comparison strategy's converter
  std::optional<ToolpathGcodeConverter> converter_;
  // With a report folder: the slice's text as it came and as it went, until the page is written.
  std::string slice_input_;
  std::string slice_output_;
  bool report_done_ = false;
  std::string failure_;                   //!< why planning is off for this slice
  bool failure_noted_ = false;
  bool settings_noted_ = false;
};

class SliceStore {
 public:
  SliceStore(SessionOptions options, std::chrono::seconds idle_timeout)
      : options_(std::move(options)), idle_timeout_(idle_timeout) {}

  //! The slice's session, created on first use; idle ones are dropped on the way, and beyond
  //! kMaxIdleSessions the least recently used idle ones.
  std::shared_ptr<SliceSession> get(const std::string& uuid);
  //! A complete slice's state goes at once: an engine per slice would otherwise leave one per slice
  //! until the idle timeout.
  void drop(const std::string& uuid);
  std::size_t size();

  static constexpr std::size_t kMaxIdleSessions = 16;

 private:
  std::mutex mutex_;
  SessionOptions options_;
  std::chrono::seconds idle_timeout_;
  std::map<std::string, std::shared_ptr<SliceSession>> sessions_;
};

}  // namespace maam::plugin
