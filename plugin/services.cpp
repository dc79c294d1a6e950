#include "services.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "converters.hpp"
#include "cura/plugins/slots/broadcast/v0/broadcast.grpc.pb.h"
#include "cura/plugins/slots/handshake/v0/handshake.grpc.pb.h"
#include "cura/plugins/slots/postprocess/v0/modify.grpc.pb.h"
#include "maam/error.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/plan/planner.hpp"
#include "maam/plugins/slots/multiaxis/v0/multiaxis.grpc.pb.h"
#include "maam/version.hpp"
#include "slice_session.hpp"

namespace maam::plugin {
namespace {

namespace hs = cura::plugins::slots::handshake::v0;
namespace bc = cura::plugins::slots::broadcast::v0;
namespace pp = cura::plugins::slots::postprocess::v0::modify;
namespace ma = maam::plugins::slots::multiaxis::v0;

constexpr const char* kPluginName = "maam";
//! Matches the engine's "0.1.0-alpha" under its semver library; ^, ~ and * would hang it.
constexpr const char* kSlotVersionRange = ">=0.0.1 <0.2.0";

std::string metadata(const grpc::ServerContext* context, const char* key) {
  const auto& md = context->client_metadata();
  const auto it = md.find(key);
  return it == md.end() ? std::string() : std::string(it->second.data(), it->second.size());
}

std::string slice_key(const grpc::ServerContext* context) {
  std::string uuid = metadata(context, "cura-engine-uuid");
  return uuid.empty() ? std::string("(no cura-engine-uuid)") : uuid;
}

class Handshake final : public hs::HandshakeService::Service {
  grpc::Status Call(grpc::ServerContext* context, const hs::CallRequest* request, hs::CallResponse* response) override {
    const Slot slot = SlotIdConverter{}(request->slot_id());
    std::fprintf(stderr, "maam-plugin: handshake from %s for slot %d (version %s, peer %s)\n",
                 request->plugin_name().c_str(), int(request->slot_id()), request->version().c_str(),
                 context->peer().c_str());
    if (slot != Slot::postprocess_modify)
      std::fprintf(stderr, "maam-plugin: note: this plugin serves the postprocess slot (101), asked for %d\n",
                   int(request->slot_id()));
    response->set_slot_version_range(kSlotVersionRange);
    response->set_plugin_name(kPluginName);
    response->set_plugin_version(maam::version());
    // Without this subscription the engine never broadcasts the settings.
    response->add_broadcast_subscriptions(cura::plugins::v0::SETTINGS_BROADCAST);
    return grpc::Status::OK;
  }
};

class Broadcast final : public bc::BroadcastService::Service {
 public:
  explicit Broadcast(SliceStore& store) : store_(store) {}
  grpc::Status BroadcastSettings(grpc::ServerContext* context, const bc::BroadcastServiceSettingsRequest* request,
                                 google::protobuf::Empty*) override {
    PluginSettings settings = BroadcastSettingsConverter{}(*request);
    const std::string key = slice_key(context);
    std::fprintf(stderr, "maam-plugin: settings for slice %s: enable=%s machine=%s%s\n", key.c_str(),
                 settings.enable ? "yes" : "no", settings.machine.c_str(),
                 settings.profile_file.empty() ? "" : (" profile_file=" + settings.profile_file).c_str());
    for (const std::string& p : settings.problems) std::fprintf(stderr, "maam-plugin: setting: %s\n", p.c_str());
    auto session = store_.get(key);
    std::lock_guard lock(session->mutex);
    session->set_settings(std::move(settings));
    return grpc::Status::OK;
  }

 private:
  SliceStore& store_;
};

class Postprocess final : public pp::PostprocessModifyService::Service {
 public:
  explicit Postprocess(SliceStore& store) : store_(store) {}
  grpc::Status Call(grpc::ServerContext* context, const pp::CallRequest* request, pp::CallResponse* response) override {
    const std::string key = slice_key(context);
    auto session = store_.get(key);
    std::unique_lock lock(session->mutex);
    // The engine waits 5 minutes; another host may wait less, and says so in the call's deadline.
    std::optional<double> waits_s;
    if (context->deadline() != std::chrono::system_clock::time_point::max())
      waits_s = std::chrono::duration<double>(context->deadline() - std::chrono::system_clock::now()).count();
    Answer a = session->postprocess(request->gcode_word(), kAnswerLimit, waits_s);
    if (session->complete()) {
      lock.unlock();
      store_.drop(key);
    }
    if (!a.ok) {
      std::fprintf(stderr, "maam-plugin: error: %s\n", a.error.c_str());
      return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "maam: " + a.error);
    }
    response->set_gcode_word(std::move(a.gcode));
    return grpc::Status::OK;
  }

 private:
  SliceStore& store_;
};

//! The own slot: structured layers in, G-code chunks and the report out.
class MultiAxis final : public ma::MultiAxisService::Service {
 public:
  explicit MultiAxis(std::filesystem::path profiles_dir) : profiles_dir_(std::move(profiles_dir)) {}

  grpc::Status Plan(grpc::ServerContext*, grpc::ServerReaderWriter<ma::PlanResponse, ma::PlanRequest>* stream) override {
    ma::PlanRequest request;
    if (!stream->Read(&request) || !request.has_machine())
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "maam: the first message of a Plan stream must name the machine (profile_name or profile_json)");
    maam::MachineProfile profile;
    try {
      profile = load(request.machine());
    } catch (const std::exception& e) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::string("maam: machine: ") + e.what());
    }
    maam::PlannerSettings settings = maam::PlannerSettings::from_profile(profile);
    if (request.machine().singular_angle_deg() > 0.0 && request.machine().singular_angle_deg() < 45.0)
      settings.singular_angle_rad = maam::deg_to_rad(request.machine().singular_angle_deg());
    maam::PrintJob job;
    while (stream->Read(&request)) {
      if (!request.has_layer()) continue;
      MultiAxisLayerConverter{}(request.layer(), profile.default_width_mm, profile.thickness_min_mm, job);
    }
    const maam::PlanResult result = maam::plan(job, profile, settings);
    std::ostringstream text;
    maam::write_gcode(text, result.trajectory, profile,
                      {fmt::format("generated by maam-plugin {} (multiaxis slot)", maam::version()),
                       fmt::format("machine profile: {}", profile.name), "collision checking: off"});
    const std::string gcode = text.str();
    std::istringstream again(gcode);
    const maam::ExecutionStats executed = maam::execute_gcode(again, profile);
    // Chunks end at line ends and stay far below the 4 MiB a client receives by default.
    constexpr std::size_t kChunk = std::size_t(1) << 20;
    for (std::size_t pos = 0; pos < gcode.size();) {
      std::size_t end = std::min(gcode.size(), pos + kChunk);
      if (end < gcode.size()) {
        const std::size_t nl = gcode.rfind('\n', end - 1);
        if (nl != std::string::npos && nl >= pos) end = nl + 1;
      }
      ma::PlanResponse chunk;
      chunk.set_gcode_chunk(gcode.substr(pos, end - pos));
      if (!stream->Write(chunk)) return grpc::Status(grpc::StatusCode::CANCELLED, "maam: the client went away");
      pos = end;
    }
    nlohmann::ordered_json report;
    report["machine"] = profile.name;
    report["layers"] = job.layers.size();
    report["waypoints"] = {{"read", job.waypoints_read}, {"printed", result.summary.waypoints_planned},
                           {"not_printed", job.skipped.size() + result.summary.not_printed.size()}};
    report["breaks"] = result.summary.breaks.size();
    report["executed"] = {{"extruding_segments", executed.extruding_segments},
                          {"out_of_band_share", executed.out_of_band_share()}};
    ma::PlanResponse last;
    last.set_report_json(report.dump(2));
    stream->Write(last);
    return grpc::Status::OK;
  }

 private:
  maam::MachineProfile load(const ma::Machine& m) const {
    if (m.has_profile_json()) {
      const auto file = std::filesystem::temp_directory_path() / fmt::format("maam_profile_{}.json", std::hash<std::string>{}(m.profile_json()));
      std::ofstream(file, std::ios::binary) << m.profile_json();
      return maam::load_machine_profile(file);
    }
    const auto local = profiles_dir_ / (m.profile_name() + ".json");
    if (!profiles_dir_.empty() && std::filesystem::exists(local)) return maam::load_machine_profile(local);
    return maam::load_machine_profile(maam::resolve_machine_profile(m.profile_name()));
  }
  std::filesystem::path profiles_dir_;
};

}  // namespace

struct PluginServices::Impl {
  Impl(const SessionOptions& options, std::chrono::seconds idle)
      : store(options, idle), broadcast(store), postprocess(store), multiaxis(options.profiles_dir) {}
  SliceStore store;
  Handshake handshake;
  Broadcast broadcast;
  Postprocess postprocess;
  MultiAxis multiaxis;
};

PluginServices::PluginServices(const SessionOptions& options, std::chrono::seconds idle_timeout)
    : impl_(std::make_unique<Impl>(options, idle_timeout)) {}

PluginServices::~PluginServices() = default;

void PluginServices::register_on(grpc::ServerBuilder& builder) {
  builder.RegisterService(&impl_->handshake);
  builder.RegisterService(&impl_->broadcast);
  builder.RegisterService(&impl_->postprocess);
  builder.RegisterService(&impl_->multiaxis);
}

}  // namespace maam::plugin
