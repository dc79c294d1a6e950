// maam-host: the engine's side of the plugin protocol, for CI and tests. Starts the plugin as
// the slicer does, handshakes and judges the answer as the engine would, broadcasts renamed
// settings, streams G-code in one of the engines' chunk orders and writes the joined result.
// Exit status 0: the engine would have kept the plugin; 1: it would have died or hung; 2: usage.
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cura/plugins/slots/broadcast/v0/broadcast.grpc.pb.h"
#include "cura/plugins/slots/handshake/v0/handshake.grpc.pb.h"
#include "cura/plugins/slots/postprocess/v0/modify.grpc.pb.h"
#include "local_plugin.hpp"
#include "semver_range.hpp"

namespace {

namespace hs = cura::plugins::slots::handshake::v0;
namespace bc = cura::plugins::slots::broadcast::v0;
namespace pp = cura::plugins::slots::postprocess::v0::modify;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr int kEngineReceiveLimit = 4 << 20;  // gRPC's default: the engine sets no other
constexpr const char* kEngineSlotVersion = "0.1.0-alpha";

struct Part {
  std::string text;
  bool header = false;
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(path + ": cannot open");
  // In one read into a string of the file's size: a slice's G-code is tens of MB.
  std::string text(std::size_t(in.tellg()), '\0');
  in.seekg(0);
  if (!in.read(text.data(), std::streamsize(text.size()))) throw std::runtime_error(path + ": cannot read");
  return text;
}

//! Cuts a whole file into header, start code, layers and end code, and orders the calls the way
//! the chosen engine does.
std::vector<Part> split(const std::string& text, const std::string& style) {
  if (style == "whole") return {{text, false}};
  std::vector<std::size_t> starts;  // line starts
  for (std::size_t p = 0; p < text.size();) {
    starts.push_back(p);
    const std::size_t nl = text.find('\n', p);
    p = nl == std::string::npos ? text.size() : nl + 1;
  }
  auto line = [&](std::size_t i) {
    const std::size_t b = starts[i];
    const std::size_t e = i + 1 < starts.size() ? starts[i + 1] : text.size();
    return std::string_view(text).substr(b, e - b);
  };
  const std::size_t n = starts.size();
  auto at = [&](std::size_t i) { return i < n ? starts[i] : text.size(); };
  std::size_t i = 0;
  while (i < n && line(i).starts_with(";") && !line(i).starts_with(";LAYER:")) ++i;
  const std::size_t header_end = i;
  std::vector<std::size_t> layer_lines;
  for (std::size_t k = header_end; k < n; ++k)
    if (line(k).starts_with(";LAYER:")) layer_lines.push_back(k);
  std::size_t end_start = n;
  if (!layer_lines.empty()) {
    for (std::size_t k = layer_lines.back(); k < n; ++k) {
      if (line(k).starts_with(";TIME_ELAPSED:")) end_start = k + 1;
      if (line(k).starts_with(";End of Gcode")) {
        end_start = k;
        break;
      }
    }
  }
  std::string header = text.substr(0, at(header_end));
  const std::size_t first_layer = layer_lines.empty() ? end_start : layer_lines.front();
  std::string start = text.substr(at(header_end), at(first_layer) - at(header_end));
  std::vector<std::string> layers;
  for (std::size_t k = 0; k < layer_lines.size(); ++k) {
    const std::size_t e = k + 1 < layer_lines.size() ? layer_lines[k + 1] : end_start;
    layers.push_back(text.substr(at(layer_lines[k]), at(e) - at(layer_lines[k])));
  }
  std::string end = text.substr(at(end_start));
  // The parts take the texts over: no second copy of the slice.
  std::vector<Part> parts;
  if (style == "header-first") {
    // The main branch: everything buffered, header first, one part per layer and per snippet.
    parts.push_back({std::move(header), true});
    if (!start.empty()) parts.push_back({std::move(start), false});
    for (auto& l : layers) parts.push_back({std::move(l), false});
    if (!end.empty()) parts.push_back({std::move(end), false});
    return parts;
  }
  // Engines 5.5-5.13: start code, per-layer flushes (some empty), the header, then the end code
  // in the last flush (as the released 5.5.0 sends them).
  parts.push_back({std::move(start), false});
  parts.push_back({std::string(), false});
  for (std::size_t k = 0; k < layers.size(); ++k) {
    parts.push_back({std::move(layers[k]), false});
    if (k % 2 == 0) parts.push_back({std::string(), false});
  }
  parts.push_back({std::move(header), true});
  parts.push_back({std::move(end), false});
  return parts;
}

struct Slice {
  std::string name;
  std::string uuid;
  std::string settings_file;
  std::string output;
  std::vector<Part> parts;
  std::vector<std::string> answers;
  std::size_t next = 0;
  std::size_t bytes_sent = 0, bytes_received = 0, largest_answer = 0;
  double call_s = 0.0;
};

class Engine {
 public:
  //! `call_deadline_s`: how long each call may take before the engine gives up (its 5 minutes).
  Engine(std::shared_ptr<grpc::Channel> channel, std::string package_version, double call_deadline_s)
      : handshake_(hs::HandshakeService::NewStub(channel)),
        broadcast_(bc::BroadcastService::NewStub(channel)),
        postprocess_(pp::PostprocessModifyService::NewStub(channel)),
        package_version_(std::move(package_version)),
        call_deadline_(std::chrono::duration_cast<std::chrono::system_clock::duration>(
            std::chrono::duration<double>(call_deadline_s))) {}

  //! Returns an empty string when the engine would carry on, else why it would not.
  std::string start(Slice& slice, json& summary) {
    grpc::ClientContext ctx;
    prepare(ctx, slice);
    hs::CallRequest req;
    req.set_slot_id(cura::plugins::v0::POSTPROCESS_MODIFY);
    req.set_version(kEngineSlotVersion);
    req.set_plugin_name("maam");
    req.set_plugin_version(package_version_);
    hs::CallResponse resp;
    const grpc::Status st = handshake_->Call(&ctx, req, &resp);
    if (!st.ok()) return fmt::format("handshake failed with status {}: {}", int(st.error_code()), st.error_message());
    const maam::host::RangeVerdict verdict = maam::host::check_range(kEngineSlotVersion, resp.slot_version_range());
    bool subscribed = false;
    for (int s : resp.broadcast_subscriptions()) subscribed = subscribed || s == cura::plugins::v0::SETTINGS_BROADCAST;
    summary["handshake"] = {{"slot_version_range", resp.slot_version_range()},
                            {"verdict", maam::host::to_string(verdict)},
                            {"plugin_name", resp.plugin_name()},
                            {"plugin_version", resp.plugin_version()},
                            {"subscribes_settings_broadcast", subscribed}};
    if (verdict == maam::host::RangeVerdict::engine_hangs)
      return "slot_version_range '" + resp.slot_version_range() + "' makes the engine hang";
    if (verdict != maam::host::RangeVerdict::matches)
      std::fprintf(stderr, "maam-host: warning: slot_version_range '%s' %s %s (the engine only logs this)\n",
                   resp.slot_version_range().c_str(), maam::host::to_string(verdict), kEngineSlotVersion);
    if (resp.plugin_name().empty() || resp.plugin_version().empty())
      return "handshake reply without plugin_name or plugin_version";
    if (!subscribed) {
      std::fprintf(stderr, "maam-host: warning: the plugin does not subscribe to SETTINGS_BROADCAST: no settings sent\n");
      return {};
    }
    bc::BroadcastServiceSettingsRequest settings;
    auto& global = *settings.mutable_global_settings()->mutable_settings();
    global["machine_name"] = "maam-host";  // a stock machine setting, not ours
    if (!slice.settings_file.empty()) {
      const json values = json::parse(read_file(slice.settings_file));
      for (const auto& [key, value] : values.items()) {
        std::string text = value.is_string() ? value.get<std::string>()
                           : value.is_boolean() ? (value.get<bool>() ? "True" : "False")
                                                : value.dump();
        // The slicer renames only its plugins' settings; the engine's own keep their names.
        const std::string name = key.starts_with("maam_") ? renamed(key) : key;
        global[name] = text;
      }
    }
    settings.add_extruder_settings()->mutable_settings()->insert({"extruder_nr", "0"});
    grpc::ClientContext bctx;
    prepare(bctx, slice);
    google::protobuf::Empty empty;
    const grpc::Status bst = broadcast_->BroadcastSettings(&bctx, settings, &empty);
    if (!bst.ok()) return fmt::format("broadcast failed with status {}: {}", int(bst.error_code()), bst.error_message());
    return {};
  }

  std::string call(Slice& slice) {
    const Part& part = slice.parts[slice.next++];
    grpc::ClientContext ctx;
    prepare(ctx, slice);
    pp::CallRequest req;
    req.set_gcode_word(part.text);
    pp::CallResponse resp;
    const auto t0 = Clock::now();
    const grpc::Status st = postprocess_->Call(&ctx, req, &resp);
    slice.call_s += std::chrono::duration<double>(Clock::now() - t0).count();
    if (!st.ok())
      return fmt::format("call {} of slice {} failed with status {} ({}): the engine would terminate", slice.next,
                         slice.name, int(st.error_code()), st.error_message());
    slice.bytes_sent += part.text.size();
    slice.bytes_received += resp.gcode_word().size();
    slice.largest_answer = std::max(slice.largest_answer, resp.gcode_word().size());
    slice.answers.push_back(std::move(*resp.mutable_gcode_word()));
    return {};
  }

 private:
  std::string renamed(const std::string& key) const {
    std::string v = package_version_;
    for (char& c : v)
      if (c == '.') c = '_';
    return "_plugin__maam__" + v + "__" + key;
  }
  void prepare(grpc::ClientContext& ctx, const Slice& slice) const {
    ctx.AddMetadata("cura-engine-uuid", slice.uuid);
    ctx.AddMetadata("cura-thread-id", "0");
    ctx.set_deadline(std::chrono::system_clock::now() + call_deadline_);
  }
  std::unique_ptr<hs::HandshakeService::Stub> handshake_;
  std::unique_ptr<bc::BroadcastService::Stub> broadcast_;
  std::unique_ptr<pp::PostprocessModifyService::Stub> postprocess_;
  std::string package_version_;
  std::chrono::system_clock::duration call_deadline_;
};

std::string joined(const Slice& s) {
  // The slicer puts the header on top whatever call carried it.
  std::string out;
  std::size_t size = 0;
  for (const std::string& a : s.answers) size += a.size();
  out.reserve(size);
  for (std::size_t i = 0; i < s.parts.size() && i < s.answers.size(); ++i)
    if (s.parts[i].header) out += s.answers[i];
  for (std::size_t i = 0; i < s.parts.size() && i < s.answers.size(); ++i)
    if (!s.parts[i].header) out += s.answers[i];
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"maam-host: speaks CuraEngine's side of the plugin protocol to a plugin (tests, CI, debugging)."};
  std::string plugin, connect, style = "per-layer", summary_file, package_version = "0.1.0";
  std::vector<std::string> plugin_args;
  Slice a, b;
  a.name = "first";
  b.name = "second";
  std::string second_input, first_input;
  double max_listen_ms = 0.0;
  int repeat = 1;
  double call_deadline_s = 300.0;
  app.add_option("--plugin", plugin, "plugin binary to start on a free port (as the slicer does)");
  app.add_option("--connect", connect, "talk to a running plugin at HOST:PORT instead");
  app.add_option("--plugin-arg", plugin_args, "extra argument for the plugin (repeatable)");
  app.add_option("--input", first_input, "G-code to stream")->required();
  app.add_option("--settings", a.settings_file,
                 "JSON object of settings: the plugin's maam_* keys are renamed as the slicer does, the engine's own "
                 "(machine_width, material_diameter, ...) are sent as they are");
  app.add_option("--output", a.output, "joined answers")->required();
  app.add_option("--style", style, "call order: per-layer (engines 5.5-5.13), header-first (main branch), whole")
      ->check(CLI::IsMember({"per-layer", "header-first", "whole"}))->capture_default_str();
  app.add_option("--uuid", a.uuid, "cura-engine-uuid of the slice (default: random)");
  app.add_option("--second-input", second_input, "a second slice interleaved call by call on the same server");
  app.add_option("--second-settings", b.settings_file, "its settings");
  app.add_option("--second-output", b.output, "its joined answers");
  app.add_option("--summary", summary_file, "write the summary JSON here (default: stdout)");
  app.add_option("--package-version", package_version, "installed package version the slicer renames keys with")->capture_default_str();
  app.add_option("--max-listen-ms", max_listen_ms, "fail when the plugin takes longer to listen (0: no check)");
  app.add_option("--call-deadline", call_deadline_s, "seconds each call may take before the host gives up (the engine: 300)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--repeat", repeat,
                 "run the first slice this many times in a row, each with a new engine uuid (a soak: every answer must "
                 "equal the first run's; with --plugin the summary notes its resident memory after the 10th, 100th, 500th and the last)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (plugin.empty() == connect.empty()) {
    std::fprintf(stderr, "maam-host: give exactly one of --plugin and --connect\n");
    return 2;
  }
  std::vector<Slice*> slices{&a};
  if (!second_input.empty()) {
    if (b.output.empty()) {
      std::fprintf(stderr, "maam-host: --second-input needs --second-output\n");
      return 2;
    }
    slices.push_back(&b);
  }
  try {
    a.parts = split(read_file(first_input), style);
    if (!second_input.empty()) b.parts = split(read_file(second_input), style);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-host: %s\n", e.what());
    return 2;
  }
  for (Slice* s : slices)
    if (s->uuid.empty()) s->uuid = maam::host::random_uuid();

  json summary;
  summary["style"] = style;
  maam::host::PluginProcess child;
  std::string target = connect;
  if (!plugin.empty()) {
    child = maam::host::start_plugin(plugin, plugin_args);
    summary["listen_ms"] = child.listen_ms;
    if (child.pid <= 0) {
      std::fprintf(stderr, "maam-host: the plugin never listened on port %d: the engine would fail with connection refused\n",
                   child.port);
      return 1;
    }
    if (max_listen_ms > 0.0 && child.listen_ms > max_listen_ms) {
      std::fprintf(stderr, "maam-host: the plugin took %.1f ms to listen (limit %.1f ms)\n", child.listen_ms, max_listen_ms);
      maam::host::stop_plugin(child);
      return 1;
    }
    target = fmt::format("127.0.0.1:{}", child.port);
  }

  grpc::ChannelArguments channel_args;
  channel_args.SetMaxReceiveMessageSize(kEngineReceiveLimit);
  channel_args.SetMaxSendMessageSize(-1);
  Engine engine(grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), channel_args), package_version,
                call_deadline_s);

  std::string failure;
  for (Slice* s : slices) {
    json part;
    failure = engine.start(*s, part);
    summary["slices"][s->name] = part;
    if (!failure.empty()) break;
  }
  // Calls round-robin over the slices: interleaved slices must stay apart on the plugin's side.
  for (bool more = true; failure.empty() && more;) {
    more = false;
    for (Slice* s : slices) {
      if (s->next >= s->parts.size() || !failure.empty()) continue;
      failure = engine.call(*s);
      more = true;
    }
  }
  if (failure.empty() && repeat > 1) {
    const std::string first_out = joined(a);
    json soak;
    std::size_t differing = 0;
    for (int r = 2; r <= repeat && failure.empty(); ++r) {
      Slice s;
      s.name = "repeat";
      s.settings_file = a.settings_file;
      s.parts = a.parts;
      s.uuid = maam::host::random_uuid();
      json part;
      failure = engine.start(s, part);
      while (failure.empty() && s.next < s.parts.size()) failure = engine.call(s);
      if (failure.empty() && joined(s) != first_out) ++differing;
      if (child.pid > 0 && (r == std::min(repeat, 10) || r == 100 || r == 500 || r == repeat))
        soak["resident_kb_after_slice"][std::to_string(r)] = maam::host::resident_kb(child.pid);
    }
    soak["slices"] = repeat;
    soak["differing_from_the_first"] = differing;
    summary["repeat"] = soak;
    if (failure.empty() && differing > 0) failure = fmt::format("{} of {} repeated slices differ from the first", differing, repeat - 1);
  }
  maam::host::stop_plugin(child);
  for (Slice* s : slices) {
    json& j = summary["slices"][s->name];
    j["uuid"] = s->uuid;
    j["calls"] = s->next;
    j["bytes_sent"] = s->bytes_sent;
    j["bytes_received"] = s->bytes_received;
    j["largest_answer"] = s->largest_answer;
    j["call_time_s"] = s->call_s;
    if (failure.empty()) {
      const std::string out = joined(*s);
      std::ofstream f(s->output, std::ios::binary);
      f.write(out.data(), std::streamsize(out.size()));
      if (!f) {
        std::fprintf(stderr, "maam-host: cannot write %s\n", s->output.c_str());
        return 2;
      }
    }
  }
  summary["engine"] = failure.empty() ? "keeps the plugin" : "would terminate: " + failure;
  const std::string text = summary.dump(2) + "\n";
  if (summary_file.empty()) std::fputs(text.c_str(), stdout);
  else std::ofstream(summary_file) << text;
  if (!failure.empty()) {
    std::fprintf(stderr, "maam-host: %s\n", failure.c_str());
    return 1;
  }
  return 0;
}
