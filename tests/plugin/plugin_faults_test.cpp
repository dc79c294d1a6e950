// maam-plugin as a process under what a misbehaving engine or network does to it. After every
// fault the plugin must still be running and answer a normal slice byte for byte as at the start;
// the fault's own calls get OK wherever an answer exists.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <climits>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cura/plugins/slots/broadcast/v0/broadcast.grpc.pb.h"
#include "cura/plugins/slots/handshake/v0/handshake.grpc.pb.h"
#include "cura/plugins/slots/postprocess/v0/modify.grpc.pb.h"
#include "local_plugin.hpp"

namespace {

namespace bc = cura::plugins::slots::broadcast::v0;
namespace pp = cura::plugins::slots::postprocess::v0::modify;

constexpr std::size_t kMiB = std::size_t(1) << 20;

//! A small print in the part-frame tool-vector dialect: `layers` layers ending in Cura's end code.
std::vector<std::string> slice_chunks(int layers, int moves_per_layer) {
  std::vector<std::string> chunks{";FLAVOR:Marlin\n;TIME:60\nM83\n"};
  for (int k = 0; k < layers; ++k) {
    std::string c = fmt::format(";LAYER:{}\nG0 X0 Y0 Z{:.1f}\n", k, 0.2 * (k + 1));
    for (int i = 1; i <= moves_per_layer; ++i)
      c += fmt::format("G1 X{:.3f} Y{:.3f} Z{:.1f} I0.2 J0.1 K0.97 E0.05 F1200\n", 0.3 * (i % 200), (i % 7) * 0.25 + 0.01 * (i / 200),
                       0.2 * (k + 1));
    chunks.push_back(std::move(c));
  }
  chunks.push_back(";End of Gcode\n");
  return chunks;
}

class Faults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plugin_ = maam::host::start_plugin(MAAM_BINARY_DIR "/maam-plugin", {"--profiles", MAAM_SOURCE_DIR "/machine_profiles"});
    ASSERT_GT(plugin_.pid, 0) << "maam-plugin did not start";
    reference_chunks_ = slice_chunks(4, 60);
    reference_ = run_slice(maam::host::random_uuid(), reference_chunks_);
    ASSERT_NE(reference_.find("; maam "), std::string::npos) << "the reference slice was not planned";
    start_kb_ = maam::host::resident_kb(plugin_.pid);
  }
  static void TearDownTestSuite() {
    std::fprintf(stderr, "plugin resident memory: %ld kB after the first slice, %ld kB after the faults\n", start_kb_,
                 maam::host::resident_kb(plugin_.pid));
    maam::host::stop_plugin(plugin_);
  }

  static std::shared_ptr<grpc::Channel> channel() {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(INT_MAX);  // to see what the plugin answers, whatever its size
    args.SetMaxSendMessageSize(-1);
    return grpc::CreateCustomChannel(fmt::format("127.0.0.1:{}", plugin_.port), grpc::InsecureChannelCredentials(), args);
  }
  static void metadata(grpc::ClientContext& ctx, const std::string& uuid, int thread = 0) {
    ctx.AddMetadata("cura-engine-uuid", uuid);
    ctx.AddMetadata("cura-thread-id", std::to_string(thread));
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
  }
  static grpc::Status broadcast(const std::string& uuid, const std::map<std::string, std::string>& values) {
    bc::BroadcastServiceSettingsRequest r;
    for (const auto& [k, v] : values) (*r.mutable_global_settings()->mutable_settings())[k] = v;
    grpc::ClientContext ctx;
    metadata(ctx, uuid);
    google::protobuf::Empty empty;
    return bc::BroadcastService::NewStub(channel())->BroadcastSettings(&ctx, r, &empty);
  }
  static grpc::Status call(const std::string& uuid, const std::string& text, std::string& answer, int thread = 0) {
    pp::CallRequest req;
    req.set_gcode_word(text);
    pp::CallResponse resp;
    grpc::ClientContext ctx;
    metadata(ctx, uuid, thread);
    const grpc::Status st = pp::PostprocessModifyService::NewStub(channel())->Call(&ctx, req, &resp);
    answer = resp.gcode_word();
    return st;
  }
  //! A new slice with planning on, broadcast: its uuid.
  static std::string planned_slice() {
    const std::string uuid = maam::host::random_uuid();
    EXPECT_TRUE(broadcast(uuid, on()).ok());
    return uuid;
  }
  //! One layer long enough to be planned while the client does something else.
  static pp::CallRequest long_layer() {
    pp::CallRequest req;
    req.set_gcode_word(slice_chunks(1, 20000)[1]);
    return req;
  }
  static std::map<std::string, std::string> on() { return {{"_plugin__maam__0_1_0__maam_enable", "True"}}; }
  //! A whole slice: its broadcast, then its chunks in order; the joined answers.
  static std::string run_slice(const std::string& uuid, const std::vector<std::string>& chunks, int thread = 0) {
    EXPECT_TRUE(broadcast(uuid, on()).ok());
    std::string out, answer;
    for (const std::string& c : chunks) {
      const grpc::Status st = call(uuid, c, answer, thread);
      EXPECT_TRUE(st.ok()) << st.error_message();
      out += answer;
    }
    return out;
  }
  //! Still running, and a fresh slice comes back as the first one did.
  static void expect_healthy(const char* after) {
    ASSERT_TRUE(maam::host::running(plugin_)) << "the plugin died after " << after;
    EXPECT_EQ(run_slice(maam::host::random_uuid(), reference_chunks_), reference_) << "after " << after;
  }
  static int raw_socket() {
    const int s = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(std::uint16_t(plugin_.port));
    EXPECT_EQ(connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    return s;
  }

  static maam::host::PluginProcess plugin_;
  static std::vector<std::string> reference_chunks_;
  static std::string reference_;
  static long start_kb_;
};

maam::host::PluginProcess Faults::plugin_;
std::vector<std::string> Faults::reference_chunks_;
std::string Faults::reference_;
long Faults::start_kb_ = 0;

TEST_F(Faults, GarbageBytesOnThePort) {
  std::mt19937 rng(7);
  std::string junk(64 * 1024, '\0');
  for (char& c : junk) c = char(rng());
  const int s = raw_socket();
  EXPECT_GT(write(s, junk.data(), junk.size()), 0);
  close(s);
  expect_healthy("64 kB of random bytes");
}

TEST_F(Faults, AHalfOpenConnectionBlocksNoOne) {
  const int s = raw_socket();
  const std::string preface = "PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";  // and then nothing
  EXPECT_GT(write(s, preface.data(), preface.size()), 0);
  expect_healthy("a connection left open after the HTTP/2 preface");
  close(s);
}

TEST_F(Faults, AConnectionDroppedMidCall) {
  // A client process killed while its call is being planned: the plugin plans on, answers no one.
  const std::string uuid = planned_slice();
  const pid_t child = fork();
  if (child == 0) {
    std::string answer;
    (void)call(uuid, long_layer().gcode_word(), answer);
    _exit(0);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  expect_healthy("a client killed mid-call");
}

TEST_F(Faults, ACallBeforeAnyBroadcastIsAnsweredUnchanged) {
  std::string answer;
  const std::string chunk = reference_chunks_[1];
  ASSERT_TRUE(call(maam::host::random_uuid(), chunk, answer).ok());
  EXPECT_EQ(answer, chunk) << "no settings: the checkbox is off";
  expect_healthy("a call before any broadcast");
}

TEST_F(Faults, ACancelledCall) {
  grpc::ClientContext ctx;
  metadata(ctx, planned_slice());
  std::thread cancel([&ctx] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ctx.TryCancel();
  });
  pp::CallResponse resp;
  const grpc::Status st = pp::PostprocessModifyService::NewStub(channel())->Call(&ctx, long_layer(), &resp);
  cancel.join();
  EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::CANCELLED) << st.error_message();
  expect_healthy("a call the client cancelled");
}

TEST_F(Faults, ADeadlineThatExpiresWhilePlanning) {
  grpc::ClientContext ctx;
  ctx.AddMetadata("cura-engine-uuid", planned_slice());
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(20));
  pp::CallResponse resp;
  const grpc::Status st = pp::PostprocessModifyService::NewStub(channel())->Call(&ctx, long_layer(), &resp);
  // Either the plugin answered inside the deadline (planning cut short) or the client gave up.
  EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
  if (st.ok()) {
    EXPECT_FALSE(resp.gcode_word().empty());
  }
  expect_healthy("a 20 ms deadline on a long call");
}

TEST_F(Faults, MessagesOver4And64MiB) {
  for (const std::size_t mib : {5, 65}) {
    const std::string uuid = maam::host::random_uuid();
    ASSERT_TRUE(broadcast(uuid, on()).ok());
    std::string big = ";LAYER:0\n";
    const std::string line = "; " + std::string(98, 'x') + "\n";  // comment lines: the answer is as large
    while (big.size() < mib * kMiB) big += line;
    std::string answer;
    const grpc::Status st = call(uuid, big, answer);
    // No answer the engine can receive (4 MiB) holds it: a clear error, never a crash or a hang.
    ASSERT_FALSE(st.ok()) << mib << " MiB answered with " << answer.size() << " bytes";
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(st.error_message().find("smaller chunks"), std::string::npos) << st.error_message();
    expect_healthy("a message over 4 MiB");
  }
  // Over 4 MiB whose answer fits: planned. The same moves with long decimals the answer drops.
  std::string padded = ";LAYER:0\nG0 X0 Y0 Z0.2\n";
  for (int i = 1; padded.size() < 5 * kMiB; ++i)
    padded += fmt::format("G1 X{:.3f}0000000000000000000000000 Y{:.3f}000000000000000000000000 Z0.2 I0.2 J0.1 "
                          "K0.97 E0.05000000000000000 F1200\n",
                          0.3 * (i % 300), 0.25 * (i % 7));
  padded += ";End of Gcode\n";
  const std::string uuid = maam::host::random_uuid();
  ASSERT_TRUE(broadcast(uuid, on()).ok());
  std::string answer;
  const grpc::Status st = call(uuid, padded, answer);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_LE(answer.size(), 4 * kMiB);
  EXPECT_NE(answer.find("; maam "), std::string::npos) << "planned, not passed through";
}

TEST_F(Faults, AnEngineRestartedWithANewUuidMidSlice) {
  const std::string first = maam::host::random_uuid();
  ASSERT_TRUE(broadcast(first, on()).ok());
  std::string answer;
  for (std::size_t i = 0; i < reference_chunks_.size() / 2; ++i) ASSERT_TRUE(call(first, reference_chunks_[i], answer).ok());
  // The engine died and a new one slices the same part: its answers are those of a clean start.
  EXPECT_EQ(run_slice(maam::host::random_uuid(), reference_chunks_), reference_);
  expect_healthy("a slice left half done");
}

TEST_F(Faults, UnknownAndMalformedSettings) {
  const std::string uuid = maam::host::random_uuid();
  ASSERT_TRUE(broadcast(uuid, {{"_plugin__maam__0_1_0__maam_enable", "True"},
                               {"_plugin__maam__0_1_0__maam_singular_angle", "abc"},
                               {"_plugin__maam__0_1_0__maam_collision", std::string("\xff\xfe\0x", 4)},
                               {"_plugin__maam__9_9_9__maam_no_such_setting", "1"},
                               {"machine_width", "-5"},
                               {"material_diameter", "NaN"},
                               {std::string("\x01\x02", 2), std::string(1000, '\xff')}})
                  .ok());
  std::string answer;
  const grpc::Status st = call(uuid, reference_chunks_[1], answer);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_NE(answer.find("; maam: setting: "), std::string::npos) << "the unusable values are named in the G-code";
  expect_healthy("malformed settings");
}

TEST_F(Faults, EightSlicesAtOnceEachAsAlone) {
  std::vector<std::vector<std::string>> chunks;
  std::vector<std::string> alone;
  for (int s = 0; s < 8; ++s) {
    chunks.push_back(slice_chunks(2 + s % 3, 30 + 7 * s));
    alone.push_back(run_slice(maam::host::random_uuid(), chunks.back()));
  }
  // Interleaved chunk by chunk from one thread, then concurrently from eight.
  std::vector<std::string> uuids, outs(8);
  for (int s = 0; s < 8; ++s) {
    uuids.push_back(maam::host::random_uuid());
    ASSERT_TRUE(broadcast(uuids[std::size_t(s)], on()).ok());
  }
  for (std::size_t i = 0; i < 6; ++i)
    for (std::size_t s = 0; s < 8; ++s) {
      if (i >= chunks[s].size()) continue;
      std::string answer;
      ASSERT_TRUE(call(uuids[s], chunks[s][i], answer, int(s)).ok());
      outs[s] += answer;
    }
  for (std::size_t s = 0; s < 8; ++s) EXPECT_EQ(outs[s], alone[s]) << "interleaved slice " << s;
  std::vector<std::string> concurrent(8);
  std::vector<std::thread> threads;
  for (int s = 0; s < 8; ++s)
    threads.emplace_back([&, s] { concurrent[std::size_t(s)] = run_slice(maam::host::random_uuid(), chunks[std::size_t(s)], s); });
  for (std::thread& t : threads) t.join();
  for (std::size_t s = 0; s < 8; ++s) EXPECT_EQ(concurrent[s], alone[s]) << "concurrent slice " << s;
  expect_healthy("eight slices at once");
}

}  // namespace
