// maam-plugin: the gRPC server CuraEngine talks to. Binds first, loads profiles only when a
// slice needs one, answers every recoverable problem with valid G-code and a comment.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>

#include <CLI/CLI.hpp>
#include <climits>
#include <malloc.h>
#include <cstdio>

#include <fmt/format.h>

#include "maam/version.hpp"
#include "services.hpp"
#include "slice_session.hpp"

namespace {

std::filesystem::path default_profiles_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  for (const auto& d : {exe.parent_path() / "machine_profiles", exe.parent_path().parent_path() / "machine_profiles"})
    if (std::filesystem::is_directory(d)) return d;
  return {};
}

//! Loopback only: the protocol has no authentication, and the engine runs on the same machine.
bool is_loopback(std::string address) {
  if (address == "localhost") return true;
  if (address.size() > 2 && address.front() == '[' && address.back() == ']') address = address.substr(1, address.size() - 2);
  in_addr v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // gRPC serves calls on many threads; glibc gives each its own arena, and every arena keeps the
  // freed blocks of the slices its thread planned. One arena keeps the resident memory of a
  // long-running plugin flat: over 1,000 slices +2.3 to +2.7 %. With two, the second arena's growth
  // came after the 10th slice in some runs and not in others (up to +12 %); with glibc's default,
  // +16 %. Planning through the plugin was no slower with one (bunnyHead per layer 11.4-11.6 s,
  // against 11.7-12.4 s with two).
  mallopt(M_ARENA_MAX, 1);
  CLI::App app{"maam-plugin: the CuraEngine plugin server (postprocess slot 101) and maam's multiaxis slot."};
  std::string address = "127.0.0.1";
  int port = 0;
  int idle_s = 900;
  double call_budget_s = maam::plugin::kDefaultCallBudgetS;
  std::filesystem::path profiles;
  std::string log_level = "info";
  bool allow_remote = false;
  app.add_option("--address", address, "address to listen on (loopback only, unless --allow-remote)")->capture_default_str();
  app.add_flag("--allow-remote", allow_remote,
               "listen on a non-loopback address: anyone who can reach it can send the plugin G-code to plan, "
               "and the protocol has no authentication");
  app.add_option("--port", port, "port to listen on")->required()->check(CLI::Range(1, 65535));
  app.add_option("--idle-timeout", idle_s, "seconds after which an idle slice's state is dropped")->capture_default_str();
  app.add_option("--profiles", profiles, "folder of machine profiles (default: machine_profiles beside the binary)");
  app.add_option("--call-budget", call_budget_s,
                 "seconds of planning a postprocess call may take; past them its chunk goes back unchanged with a "
                 "comment (the engine aborts the slice after 5 minutes)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--log-level", log_level, "info: a line per slice and per problem; debug: also one per planned layer")
      ->capture_default_str()
      ->check(CLI::IsMember({"info", "debug"}));
  CLI11_PARSE(app, argc, argv);
  if (!allow_remote && !is_loopback(address)) {
    std::fprintf(stderr, "maam-plugin: error: --address %s is not a loopback address; the engine talks to the plugin "
                 "on the same machine (127.0.0.1), and the protocol has no authentication. Pass --allow-remote to "
                 "listen there anyway.\n", address.c_str());
    return 2;
  }
  if (profiles.empty()) profiles = default_profiles_dir();

  maam::plugin::SessionOptions options{profiles, call_budget_s, log_level == "debug"};
  maam::plugin::PluginServices services(options, std::chrono::seconds(idle_s));

  grpc::ServerBuilder builder;
  int bound = 0;
  builder.AddListeningPort(fmt::format("{}:{}", address, port), grpc::InsecureServerCredentials(), &bound);
  builder.SetMaxReceiveMessageSize(INT_MAX);  // hosts may send a whole body; the engine sends any size
  services.register_on(builder);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || bound == 0) {
    std::fprintf(stderr, "maam-plugin: error: cannot listen on %s:%d (in use, or not a local address?)\n", address.c_str(), port);
    return 1;
  }
  std::fprintf(stderr, "maam-plugin %s: listening on %s:%d\n", maam::version(), address.c_str(), bound);
  server->Wait();
  return 0;
}
