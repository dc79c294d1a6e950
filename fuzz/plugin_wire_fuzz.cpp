// Arbitrary bytes as what the slicer sends the plugin: a length-delimited settings broadcast, then up
// to four length-delimited postprocess calls. The settings parse (values or problems) and every call
// is answered by a slice session (Answer::ok false allowed), never a crash.
// MAAM_FUZZ_WRITE_SEEDS=<folder> plugin_wire_fuzz <G-code files>: writes seeds, one per shipped
// profile and file, and exits.
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "converters.hpp"
#include "cura/plugins/slots/postprocess/v0/modify.pb.h"
#include "maam/version.hpp"
#include "plugin_settings.hpp"
#include "slice_session.hpp"

namespace {

namespace bc = cura::plugins::slots::broadcast::v0;
namespace pp = cura::plugins::slots::postprocess::v0::modify;
using google::protobuf::util::ParseDelimitedFromCodedStream;
const std::filesystem::path kProfiles = MAAM_SOURCE_DIR "/machine_profiles";

std::set<std::string> shipped_machines() {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(kProfiles))
    if (e.path().extension() == ".json") names.insert(e.path().stem().string());
  return names;
}

void write_seeds(const std::filesystem::path& folder, int argc, char** argv) {
  std::filesystem::create_directories(folder);
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '-') continue;
    std::ifstream in(argv[i], std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const std::string& machine : shipped_machines()) {
      bc::BroadcastServiceSettingsRequest broadcast;
      auto& global = *broadcast.mutable_global_settings()->mutable_settings();
      for (const auto& [key, value] : {std::pair{"maam_enable", "True"}, {"maam_collision", "False"},
                                       {"maam_singular_angle", "0"}})
        global[maam::plugin::renamed_key(key, maam::version())] = value;
      global[maam::plugin::renamed_key("maam_machine", maam::version())] = machine;
      global["machine_center_is_zero"] = "False";
      global["machine_width"] = "200";
      global["machine_depth"] = "200";
      auto& extruder = *broadcast.add_extruder_settings()->mutable_settings();
      extruder["material_diameter"] = "1.75";
      extruder["line_width"] = "0.4";
      extruder["layer_height"] = "0.2";
      std::ostringstream seed;
      google::protobuf::util::SerializeDelimitedToOstream(broadcast, &seed);
      // The chunks as an engine cuts them: before each ';LAYER:' line, at most four.
      std::size_t from = 0;
      for (int k = 0; k < 4 && from < text.size(); ++k) {
        std::size_t to = k == 3 ? std::string::npos : text.find("\n;LAYER:", from + 1);
        to = to == std::string::npos ? text.size() : to + 1;
        pp::CallRequest call;
        call.set_gcode_word(text.substr(from, to - from));
        google::protobuf::util::SerializeDelimitedToOstream(call, &seed);
        from = to;
      }
      const std::string name = std::filesystem::path(argv[i]).stem().string() + "_" + machine + ".bin";
      std::ofstream(folder / name, std::ios::binary) << seed.str();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  google::protobuf::SetLogHandler(nullptr);  // a string field with invalid UTF-8 is logged, then refused
  if (const char* folder = std::getenv("MAAM_FUZZ_WRITE_SEEDS")) {
    write_seeds(folder, *argc, *argv);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::set<std::string> machines = shipped_machines();
  google::protobuf::io::CodedInputStream in(data, int(size));
  bc::BroadcastServiceSettingsRequest broadcast;
  if (!ParseDelimitedFromCodedStream(&broadcast, &in, nullptr)) return 0;
  maam::plugin::PluginSettings settings = maam::plugin::BroadcastSettingsConverter{}(broadcast);
  // Fixed here: planning on, no collision meshes, a shipped profile, no file read or written.
  settings.enable = true;
  settings.collision = false;
  settings.profile_file.clear();
  settings.report_folder.clear();
  if (!machines.contains(settings.machine)) settings.machine = "reference_platform_bc";
  maam::plugin::SliceSession session({kProfiles}, "fuzz");
  session.set_settings(std::move(settings));
  for (int k = 0; k < 4; ++k) {
    pp::CallRequest call;
    if (!ParseDelimitedFromCodedStream(&call, &in, nullptr)) break;
    (void)session.postprocess(call.gcode_word());
  }
  return 0;
}
