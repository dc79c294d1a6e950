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

class SliceSession {
 public:
  //! `call_budget_s`: planning time per call; past it the chunk is answered unchanged.
  explicit SliceSession(std::filesystem::path profiles_dir, double call_budget_s = kDefaultCallBudgetS)
      : profiles_dir_(std::move(profiles_dir)), call_budget_s_(call_budget_s) {}

  void set_settings(PluginSettings settings);
  //! One postprocess call. Never throws; recoverable problems become comments.
  Answer postprocess(std::string_view chunk, std::size_t answer_limit = kAnswerLimit);

  std::mutex mutex;                       //!< calls of one slice are sequential; this keeps them so
  std::chrono::steady_clock::time_point last_used = std::chrono::steady_clock::now();

 private:
  bool ensure_converter(std::string& notes);
  //! The engine's header, sent on its own (the released engine sends it after its last layer,
  //! before the end code; the main branch first): the time planned so far after its time line.
  void annotate_header(std::string& out) const;

  std::filesystem::path profiles_dir_;
  double call_budget_s_;
  PluginSettings settings_;
  std::optional<ToolpathGcodeConverter> converter_;
  std::string failure_;                   //!< why planning is off for this slice
  bool failure_noted_ = false;
  bool settings_noted_ = false;
};

class SliceStore {
 public:
  SliceStore(std::filesystem::path profiles_dir, std::chrono::seconds idle_timeout,
             double call_budget_s = kDefaultCallBudgetS)
      : profiles_dir_(std::move(profiles_dir)), idle_timeout_(idle_timeout), call_budget_s_(call_budget_s) {}

  //! The slice's session, created on first use; idle ones are dropped on the way.
  std::shared_ptr<SliceSession> get(const std::string& uuid);
  std::size_t size();

 private:
  std::mutex mutex_;
  std::filesystem::path profiles_dir_;
  std::chrono::seconds idle_timeout_;
  double call_budget_s_;
  std::map<std::string, std::shared_ptr<SliceSession>> sessions_;
};

}  // namespace maam::plugin
