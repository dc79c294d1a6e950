// The plugin's own logic without a network: settings matching, the engine's range check,
// per-slice sessions and their answer limit.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "converters.hpp"
#include "maam/version.hpp"
#include "plugin_settings.hpp"
#include "semver_range.hpp"
#include "slice_session.hpp"

namespace maam::plugin {
namespace {

const char* kProfiles = MAAM_SOURCE_DIR "/machine_profiles";

std::string sample_body() {
  std::string s = ";FLAVOR:Marlin\nM83\n;LAYER:0\nG0 X0 Y0 Z0.2\n";
  for (int i = 1; i <= 40; ++i) s += fmt::format("G1 X{} Y{} I0.3 J0 K0.954 E0.05 F1200\n", i, i % 3);
  s += ";LAYER:1\nG0 X0 Y0 Z0.4\n";
  for (int i = 1; i <= 40; ++i) s += fmt::format("G1 X{} Y{} Z0.4 E0.05\n", i, i % 2);
  return s;
}

TEST(PluginSettings, MatchesRenamedKeysOfAnyPackageVersion) {
  const PluginSettings s = parse_plugin_settings({{renamed_key("maam_enable", "7.1.2"), "True"},
                                                  {"_plugin__maam__0_9_0__maam_machine", "other_machine"},
                                                  {"machine_name", "x"}});
  EXPECT_TRUE(s.enable);
  EXPECT_EQ(s.machine, "other_machine");
  EXPECT_EQ(renamed_key("maam_enable", "1.0.0"), "_plugin__maam__1_0_0__maam_enable");
}

TEST(PluginSettings, UnusableValuesAreReportedNotFatal) {
  const PluginSettings s = parse_plugin_settings({{"maam_enable", "perhaps"}, {"maam_singular_angle", "90"}});
  EXPECT_FALSE(s.enable);
  EXPECT_FALSE(s.singular_angle_deg.has_value());
  EXPECT_EQ(s.problems.size(), 2u);
  const PluginSettings t = parse_plugin_settings({{"x__maam_singular_angle", "4.5"}});
  ASSERT_TRUE(t.singular_angle_deg.has_value());
  EXPECT_DOUBLE_EQ(*t.singular_angle_deg, 4.5);
  // 0 is the Cura setting's default: the profile decides, and nothing is wrong.
  const PluginSettings u = parse_plugin_settings({{"_plugin__maam__0_1_0__maam_singular_angle", "0"}});
  EXPECT_FALSE(u.singular_angle_deg.has_value());
  EXPECT_TRUE(u.problems.empty());
}

TEST(PluginSettings, BytesThatAreNoTextAreQuotedAsEscapes) {
  // Values arrive as bytes; the messages go into G-code, which goes back as a protobuf string.
  const PluginSettings s = parse_plugin_settings({{"maam_enable", std::string("\xff\xfe\0x", 4)},
                                                  {"material_diameter", std::string(60, 'z')}});
  ASSERT_EQ(s.problems.size(), 2u);
  EXPECT_EQ(s.problems[0], "maam_enable = '\\xFF\\xFE\\x00x' is not True/False: 5-axis planning stays off");
  EXPECT_EQ(s.problems[1], "material_diameter = '" + std::string(40, 'z') +
                               "'... is not a positive number: the profile's filament diameter is used");
}

TEST(SemverRange, JudgesLikeTheEngine) {
  using host::check_range;
  using host::RangeVerdict;
  EXPECT_EQ(check_range("0.1.0-alpha", ">=0.0.1 <0.2.0"), RangeVerdict::matches);
  EXPECT_EQ(check_range("0.1.0-alpha", ">=0.1.0 <0.2.0"), RangeVerdict::does_not_match);
  EXPECT_EQ(check_range("0.1.0-alpha", "^0.1.0"), RangeVerdict::engine_hangs);
  EXPECT_EQ(check_range("0.1.0-alpha", "~0.1.0"), RangeVerdict::engine_hangs);
  EXPECT_EQ(check_range("0.1.0-alpha", "*"), RangeVerdict::engine_hangs);
  EXPECT_EQ(check_range("0.1.0-alpha", "<0.0.5 || >=0.1.0-alpha"), RangeVerdict::matches);
  EXPECT_EQ(check_range("0.1.0-alpha", ">=banana"), RangeVerdict::unparsable);
}

TEST(SlotIds, RoundTripThroughExplicitSwitches) {
  const SlotIdConverter c;
  for (auto id : {cura::plugins::v0::SETTINGS_BROADCAST, cura::plugins::v0::POSTPROCESS_MODIFY,
                  cura::plugins::v0::GCODE_PATHS_MODIFY, cura::plugins::v0::DIALECT_GENERATE})
    EXPECT_EQ(c(c(id)), id);
  EXPECT_EQ(c(cura::plugins::v0::POSTPROCESS_MODIFY), Slot::postprocess_modify);
}

TEST(BroadcastSettings, GlobalSettingsWinOverTheFirstExtruder) {
  cura::plugins::slots::broadcast::v0::BroadcastServiceSettingsRequest r;
  (*r.mutable_global_settings()->mutable_settings())[renamed_key("maam_enable", "0.1.0")] = "True";
  auto* e = r.add_extruder_settings()->mutable_settings();
  (*e)[renamed_key("maam_enable", "0.1.0")] = "False";
  (*e)[renamed_key("maam_machine", "0.1.0")] = "from_extruder";
  const PluginSettings s = BroadcastSettingsConverter{}(r);
  EXPECT_TRUE(s.enable);
  EXPECT_EQ(s.machine, "from_extruder");
}

TEST(SliceSession, CheckboxOffIsByteIdentical) {
  SliceSession session({kProfiles});
  const std::string body = sample_body() + "odd line \x01 without newline";
  const Answer a = session.postprocess(body);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.gcode, body);
}

TEST(SliceSession, ChunkingDoesNotChangeTheOutput) {
  PluginSettings on;
  on.enable = true;
  const std::string body = sample_body();
  SliceSession whole({kProfiles});
  whole.set_settings(on);
  const Answer w = whole.postprocess(body);
  ASSERT_TRUE(w.ok);
  EXPECT_NE(w.gcode, body);
  EXPECT_NE(w.gcode.find(" B"), std::string::npos) << "tilted input must turn the rotary axes";
  SliceSession split({kProfiles});
  split.set_settings(on);
  const std::size_t cut = body.find(";LAYER:1");
  std::string joined = split.postprocess(body.substr(0, cut)).gcode;
  joined += split.postprocess("").gcode;
  joined += split.postprocess(body.substr(cut)).gcode;
  EXPECT_EQ(joined, w.gcode);
}

TEST(SliceSession, TheCollisionSettingDecidesAndTheOutputSaysWhichWasUsed) {
  const std::string body = sample_body();
  PluginSettings on;
  on.enable = true;
  SliceSession checked({kProfiles});
  checked.set_settings(on);
  const Answer a = checked.postprocess(body);
  ASSERT_TRUE(a.ok);
  EXPECT_NE(a.gcode.find("collision checking on"), std::string::npos) << "on unless switched off";
  on.collision = false;
  SliceSession unchecked({kProfiles});
  unchecked.set_settings(on);
  const Answer b = unchecked.postprocess(body);
  EXPECT_NE(b.gcode.find("collision checking off"), std::string::npos);
  EXPECT_NE(b.gcode.find(" B"), std::string::npos) << "planned all the same";
  auto without_status = [](std::string g) {  // the one comment that names the setting
    const std::size_t p = g.find("collision checking");
    const std::size_t from = g.rfind('\n', p) + 1;
    return g.erase(from, g.find('\n', p) + 1 - from);
  };
  EXPECT_EQ(without_status(a.gcode), without_status(b.gcode)) << "nothing collides here: the same plan";
}

TEST(SliceSession, UnknownProfileLeavesTheGcodeUnchangedWithAComment) {
  PluginSettings on;
  on.enable = true;
  on.machine = "no_such_machine";
  SliceSession session({kProfiles});
  session.set_settings(on);
  const std::string body = sample_body();
  const Answer a = session.postprocess(body);
  ASSERT_TRUE(a.ok);
  ASSERT_TRUE(a.gcode.starts_with("; maam: 5-axis planning off"));
  EXPECT_EQ(a.gcode.substr(a.gcode.find('\n') + 1), body);
  EXPECT_EQ(session.postprocess(body).gcode, body) << "the comment is written once per slice";
}

TEST(SliceSession, AnswerOverTheLimitFallsBackToTheChunk) {
  PluginSettings on;
  on.enable = true;
  SliceSession session({kProfiles});
  session.set_settings(on);
  const std::string body = sample_body();
  const Answer a = session.postprocess(body, body.size() + 200);  // the planned answer is larger
  ASSERT_TRUE(a.ok);
  EXPECT_NE(a.gcode.find("would exceed"), std::string::npos);
  EXPECT_EQ(a.gcode.substr(a.gcode.find('\n') + 1), body);
  const Answer b = session.postprocess(body, body.size() - 1);  // not even the chunk fits
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.error.find("smaller chunks"), std::string::npos);
}

TEST(PluginSettings, TheSlicersOwnSettingsShapeThePlan) {
  const PluginSettings s = parse_plugin_settings({{"machine_width", "220"}, {"machine_depth", "220"},
                                                  {"material_diameter", "2.85"}, {"line_width", "bad"}});
  EXPECT_TRUE(s.host.bed_framed());
  EXPECT_DOUBLE_EQ(*s.host.filament_diameter_mm, 2.85);
  ASSERT_EQ(s.problems.size(), 1u);
  EXPECT_NE(s.problems[0].find("line_width = 'bad'"), std::string::npos);
}

TEST(SliceSession, ACallOverItsBudgetIsAnsweredUnchangedWithTheReason) {
  PluginSettings on;
  on.enable = true;
  const std::string body = sample_body();
  SliceSession session({kProfiles, 0.0});
  session.set_settings(on);
  const Answer a = session.postprocess(body);
  ASSERT_TRUE(a.ok) << "the host must never see an error for it";
  ASSERT_TRUE(a.gcode.starts_with("; maam: this chunk is returned unchanged (part frame): planning it would outlast "
                                  "the engine's 5-minute call deadline"))
      << a.gcode.substr(0, 200);
  EXPECT_EQ(a.gcode.substr(a.gcode.find('\n') + 1), body);
}

TEST(SliceSession, ACallersShorterDeadlineBoundsThePlanningBudget) {
  PluginSettings on;
  on.enable = true;
  const std::string body = sample_body();
  SliceSession session({kProfiles, 1000.0});
  session.set_settings(on);
  // A caller whose deadline has passed already: nothing is planned, the chunk goes back as it came.
  const Answer late = session.postprocess(body, kAnswerLimit, 0.0);
  ASSERT_TRUE(late.ok);
  // The note names the deadline that bound it: the caller's, not the engine's 5 minutes.
  EXPECT_TRUE(late.gcode.starts_with("; maam: this chunk is returned unchanged (part frame): planning it would outlast "
                                     "the caller's call deadline, 0.0 s away ("))
      << late.gcode.substr(0, 200);
  EXPECT_EQ(late.gcode.substr(late.gcode.find('\n') + 1), body);
  // A caller with time to spare gets the plan, as one that says nothing.
  SliceSession unhurried({kProfiles, 1000.0});
  unhurried.set_settings(on);
  SliceSession unsaid({kProfiles, 1000.0});
  unsaid.set_settings(on);
  const Answer planned = unhurried.postprocess(body, kAnswerLimit, 300.0);
  EXPECT_EQ(planned.gcode, unsaid.postprocess(body).gcode);
  EXPECT_EQ(planned.gcode.find("returned unchanged"), std::string::npos);
}

TEST(SliceSession, TheEnginesLateHeaderGetsThePlannedTimeSoFar) {
  PluginSettings on;
  on.enable = true;
  on.collision = false;
  const std::string body = sample_body();
  const std::string header = ";FLAVOR:Marlin\n;TIME:77\n;Filament used: 1m\n;Layer height: 0.2\n";
  SliceSession late({kProfiles});
  late.set_settings(on);
  ASSERT_TRUE(late.postprocess(body).ok);
  const std::string h = late.postprocess(header).gcode;
  const std::string prefix = fmt::format(";FLAVOR:Marlin\n;TIME:77\n; maam {} (profile reference_platform_bc, collision "
                                         "checking off): planned print time so far ", version());
  ASSERT_TRUE(h.starts_with(prefix)) << h;
  EXPECT_GT(std::stod(h.substr(prefix.size())), 0.0);
  EXPECT_NE(h.find(" s, layers 0 to 1 (the rest follows: the file's total is in its last lines)"), std::string::npos) << h;
  EXPECT_TRUE(h.ends_with(";Filament used: 1m\n;Layer height: 0.2\n"));
  SliceSession first({kProfiles});  // the main branch sends its header first
  first.set_settings(on);
  EXPECT_EQ(first.postprocess(header).gcode,
            fmt::format(";FLAVOR:Marlin\n;TIME:77\n; maam {} (profile reference_platform_bc, collision checking off): "
                        "planned print time at the end of the file (this header came before any layer was planned)\n"
                        ";Filament used: 1m\n;Layer height: 0.2\n", version()));
  on.enable = false;
  SliceSession off({kProfiles});
  off.set_settings(on);
  EXPECT_EQ(off.postprocess(header).gcode, header) << "checkbox off: byte-identical";
}

//! The answers of one slice: the body in two calls, then Cura's end code.
std::string slice_through(SliceSession& session, std::vector<std::string>* answers = nullptr) {
  const std::string body = sample_body();
  const std::size_t cut = body.find(";LAYER:1");
  std::string out;
  for (const std::string& chunk : {body.substr(0, cut), body.substr(cut), std::string(";End of Gcode\n")}) {
    const Answer a = session.postprocess(chunk);
    EXPECT_TRUE(a.ok) << a.error;
    if (answers) answers->push_back(a.gcode);
    out += a.gcode;
  }
  return out;
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(SliceSession, AReportFolderGetsTheSlicesPlanPageAndTheGcodeSaysWhere) {
  const std::filesystem::path folder = std::filesystem::path(testing::TempDir()) / "maam_report_folder_test" / "new";
  std::filesystem::remove_all(folder.parent_path());
  PluginSettings on;
  on.enable = true;
  SliceSession plain({kProfiles}, "0123456789abcdef");
  plain.set_settings(on);
  const std::string without = slice_through(plain);
  on.report_folder = folder.string();
  SliceSession reporting({kProfiles}, "0123456789abcdef");
  reporting.set_settings(on);
  std::vector<std::string> answers;
  const std::string with = slice_through(reporting, &answers);
  // The page is written once the end code has passed; the folder is made for it.
  std::vector<std::filesystem::path> pages;
  for (const auto& e : std::filesystem::directory_iterator(folder)) pages.push_back(e.path());
  ASSERT_EQ(pages.size(), 1u);
  const std::string name = pages[0].filename().string();
  EXPECT_TRUE(name.ends_with("-01234567-maam.html")) << name;
  const std::string note = "; maam: plan report written to " + pages[0].string() + "\n";
  ASSERT_TRUE(answers.back().ends_with(note)) << answers.back();
  EXPECT_EQ(answers[0].find("; maam: plan report"), std::string::npos) << "no page before the slice is complete";
  EXPECT_EQ(with.substr(0, with.size() - note.size()), without) << "the page changes nothing else in the G-code";
  const std::string html = read_text(pages[0]);
  EXPECT_TRUE(html.starts_with("<!DOCTYPE html>")) << html.substr(0, 80);
  EXPECT_NE(html.find("maam-plugin"), std::string::npos);
  EXPECT_NE(html.find("slice (engine uuid)"), std::string::npos) << "the page names the slice it shows";
  EXPECT_NE(html.find("0123456789abcdef"), std::string::npos);
  for (const char* figure : {"id=\"fig-tip-speed\"", "id=\"fig-rotary-axes\"", "id=\"fig-toolpaths\"", "id=\"fig-speed-histogram\"", "id=\"fig-machine\""})
    EXPECT_NE(html.find(figure), std::string::npos) << figure;
  // A second end code in the same slice writes no second page.
  EXPECT_EQ(reporting.postprocess(";End of Gcode\n").gcode.find("plan report"), std::string::npos);
  std::filesystem::remove_all(folder.parent_path());
}

TEST(SliceSession, AReportThatCannotBeWrittenIsAWarningNotAFailure) {
  const std::filesystem::path blocker = std::filesystem::path(testing::TempDir()) / "maam_report_blocker";
  std::ofstream(blocker) << "a file where the folder should be\n";
  PluginSettings on;
  on.enable = true;
  on.collision = false;
  on.report_folder = (blocker / "reports").string();
  SliceSession session({kProfiles}, "feedbeef");
  session.set_settings(on);
  std::vector<std::string> answers;
  slice_through(session, &answers);
  const std::string& last = answers.back();
  const std::size_t at = last.find("; maam: warning: the plan report could not be written to " + on.report_folder + "/");
  ASSERT_NE(at, std::string::npos) << last;
  EXPECT_EQ(last.find('\n', at) + 1, last.size()) << "one comment line, at the end";
  std::filesystem::remove(blocker);
}

TEST(SliceSession, DebugLoggingSaysEachPlannedLayer) {
  PluginSettings on;
  on.enable = true;
  on.collision = false;
  SliceSession quiet({kProfiles}, "aaaa");
  quiet.set_settings(on);
  testing::internal::CaptureStderr();
  slice_through(quiet);
  EXPECT_EQ(testing::internal::GetCapturedStderr().find("debug:"), std::string::npos) << "info level: no per-layer lines";
  SliceSession chatty({kProfiles, kDefaultCallBudgetS, true}, "bbbb");
  chatty.set_settings(on);
  testing::internal::CaptureStderr();
  slice_through(chatty);
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("maam-plugin: debug: slice bbbb: layer 0 planned"), std::string::npos) << log;
  EXPECT_NE(log.find("maam-plugin: debug: slice bbbb: layer 1 planned"), std::string::npos) << log;
}

TEST(SliceStore, SlicesStayApartAndIdleOnesAreDropped) {
  SliceStore store({kProfiles}, std::chrono::seconds(0));
  auto a = store.get("a");
  auto b = store.get("b");
  EXPECT_NE(a.get(), b.get());
  EXPECT_EQ(store.get("a").get(), a.get());
  a.reset();
  b.reset();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  store.get("c");  // sweeps the idle ones
  EXPECT_EQ(store.size(), 1u);
}

TEST(SliceStore, CompleteSlicesGoAtOnceAndUnfinishedOnesAreCapped) {
  SliceStore store({kProfiles}, std::chrono::hours(1));
  for (int i = 0; i < 40; ++i) store.get("unfinished " + std::to_string(i));  // never held, never complete
  EXPECT_EQ(store.size(), SliceStore::kMaxIdleSessions + 1) << "the newest plus the most recently used idle ones";
  auto held = store.get("held");
  for (int i = 0; i < 40; ++i) store.get("more " + std::to_string(i));
  EXPECT_EQ(store.get("held").get(), held.get()) << "a session in use is never dropped";
  // A slice that has passed Cura's end code is complete; dropping it frees it at once.
  PluginSettings on;
  on.enable = true;
  on.collision = false;
  auto s = store.get("complete");
  s->set_settings(on);
  EXPECT_FALSE(s->complete());
  ASSERT_TRUE(s->postprocess(sample_body()).ok);
  EXPECT_FALSE(s->complete());
  ASSERT_TRUE(s->postprocess(";End of Gcode\n").ok);
  EXPECT_TRUE(s->complete());
  const std::size_t before = store.size();
  std::weak_ptr<SliceSession> gone = s;
  s.reset();
  store.drop("complete");
  EXPECT_EQ(store.size(), before - 1);
  EXPECT_TRUE(gone.expired());
}

}  // namespace
}  // namespace maam::plugin

// The services over a real channel, in process.
#include "cura/plugins/slots/handshake/v0/handshake.grpc.pb.h"
#include "maam/plugins/slots/multiaxis/v0/multiaxis.grpc.pb.h"
#include "nlohmann/json.hpp"
#include "services.hpp"

namespace maam::plugin {
namespace {

class InProcessServer : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    services_.register_on(builder);
    server_ = builder.BuildAndStart();
    ASSERT_TRUE(server_);
    ASSERT_GT(port_, 0);
    channel_ = grpc::CreateChannel(fmt::format("127.0.0.1:{}", port_), grpc::InsecureChannelCredentials());
  }
  void TearDown() override { server_->Shutdown(); }

  PluginServices services_{SessionOptions{kProfiles}, std::chrono::seconds(60)};
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  int port_ = 0;
};

TEST_F(InProcessServer, HandshakeSubscribesToTheSettingsBroadcastWithASafeRange) {
  auto stub = cura::plugins::slots::handshake::v0::HandshakeService::NewStub(channel_);
  grpc::ClientContext ctx;
  cura::plugins::slots::handshake::v0::CallRequest req;
  req.set_slot_id(cura::plugins::v0::POSTPROCESS_MODIFY);
  req.set_version("0.1.0-alpha");
  cura::plugins::slots::handshake::v0::CallResponse resp;
  ASSERT_TRUE(stub->Call(&ctx, req, &resp).ok());
  EXPECT_EQ(host::check_range("0.1.0-alpha", resp.slot_version_range()), host::RangeVerdict::matches);
  ASSERT_EQ(resp.broadcast_subscriptions_size(), 1);
  EXPECT_EQ(resp.broadcast_subscriptions(0), cura::plugins::v0::SETTINGS_BROADCAST);
  EXPECT_EQ(resp.plugin_name(), "maam");
  EXPECT_FALSE(resp.plugin_version().empty());
}

TEST_F(InProcessServer, MultiAxisSlotPlansStructuredLayers) {
  namespace ma = maam::plugins::slots::multiaxis::v0;
  auto stub = ma::MultiAxisService::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = stub->Plan(&ctx);
  ma::PlanRequest machine;
  machine.mutable_machine()->set_profile_name("reference_platform_bc");
  ASSERT_TRUE(stream->Write(machine));
  std::size_t sent = 0;
  for (int l = 0; l < 3; ++l) {
    ma::PlanRequest req;
    ma::Layer* layer = req.mutable_layer();
    layer->set_name(std::to_string(l));
    ma::Toolpath* path = layer->add_toolpaths();
    for (int i = 0; i < 60; ++i, ++sent) {
      ma::Waypoint* w = path->add_waypoints();
      const double a = 0.1 * i;
      w->set_x_mm(10.0 * std::cos(a));
      w->set_y_mm(10.0 * std::sin(a));
      w->set_z_mm(0.3 * (l + 1));
      w->set_nx(0.3 * std::cos(a));  // tilted outwards: B and C both move
      w->set_ny(0.3 * std::sin(a));
      w->set_nz(1.0);
      w->set_thickness_mm(0.3);
    }
    ASSERT_TRUE(stream->Write(req));
  }
  ma::PlanRequest bad;
  ma::Waypoint* w = bad.mutable_layer()->add_toolpaths()->add_waypoints();
  w->set_x_mm(1.0);  // zero normal: skipped and counted, never fatal
  ++sent;
  ASSERT_TRUE(stream->Write(bad));
  stream->WritesDone();
  ma::PlanResponse resp;
  std::string gcode, report;
  while (stream->Read(&resp)) {
    if (resp.has_gcode_chunk()) {
      EXPECT_LE(resp.gcode_chunk().size(), std::size_t(1) << 20);
      gcode += resp.gcode_chunk();
    } else {
      report = resp.report_json();
    }
  }
  ASSERT_TRUE(stream->Finish().ok());
  EXPECT_NE(gcode.find(";LAYER:2"), std::string::npos);
  EXPECT_NE(gcode.find(" B"), std::string::npos);
  const auto r = nlohmann::json::parse(report);
  EXPECT_EQ(r["waypoints"]["read"], sent);
  EXPECT_EQ(r["waypoints"]["printed"], sent - 1);
  EXPECT_EQ(r["waypoints"]["not_printed"], 1);
  EXPECT_LE(r["executed"]["out_of_band_share"].get<double>(), 0.005);
}

TEST_F(InProcessServer, MultiAxisSlotRefusesAStreamWithoutAMachineClearly) {
  namespace ma = maam::plugins::slots::multiaxis::v0;
  auto stub = ma::MultiAxisService::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = stub->Plan(&ctx);
  ma::PlanRequest layer;
  layer.mutable_layer()->set_name("0");
  stream->Write(layer);
  stream->WritesDone();
  ma::PlanResponse resp;
  while (stream->Read(&resp)) {
  }
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("must name the machine"), std::string::npos);
}

}  // namespace
}  // namespace maam::plugin

#include "cura/plugins/slots/gcode_paths/v0/modify.pb.h"

namespace maam::plugin {
namespace {

// The reference gcode_paths definition models geometry only: the engine's other GCodePath fields
// must survive a read and write through it unchanged.
TEST(GcodePathsContract, KeepsFieldsItDoesNotModel) {
  cura::plugins::slots::gcode_paths::v0::modify::CallRequest request;
  request.set_layer_nr(7);
  auto* point = request.add_gcode_paths()->mutable_path()->add_path();
  point->set_x(1500);
  point->set_z(-200);
  std::string wire = request.SerializeAsString();
  // Append field 3 of the path message (the engine's flow, a double) by hand: tag 3, wire type 1.
  cura::plugins::v0::GCodePath with_flow;
  with_flow.ParseFromString(request.gcode_paths(0).SerializeAsString() + std::string("\x19\0\0\0\0\0\0\xf0\x3f", 9));
  ASSERT_FALSE(with_flow.GetReflection()->GetUnknownFields(with_flow).empty());
  cura::plugins::v0::GCodePath round_trip;
  ASSERT_TRUE(round_trip.ParseFromString(with_flow.SerializeAsString()));
  EXPECT_EQ(round_trip.SerializeAsString(), with_flow.SerializeAsString());
  EXPECT_EQ(round_trip.path().path(0).x(), 1500);
  EXPECT_EQ(round_trip.path().path(0).z(), -200);
  cura::plugins::slots::gcode_paths::v0::modify::CallRequest parsed;
  ASSERT_TRUE(parsed.ParseFromString(wire));
  EXPECT_EQ(parsed.layer_nr(), 7);
}

}  // namespace
}  // namespace maam::plugin
