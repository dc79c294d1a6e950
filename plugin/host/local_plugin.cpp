#include "local_plugin.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <thread>

#include <fmt/format.h>

namespace maam::host {

int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    close(s);
    return 0;
  }
  close(s);
  return ntohs(a.sin_port);
}

bool can_connect(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(std::uint16_t(port));
  const bool ok = connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(s);
  return ok;
}

std::string random_uuid() {
  std::random_device rd;
  std::string hex;
  for (int i = 0; i < 4; ++i) hex += fmt::format("{:08x}", rd());
  return hex.substr(0, 8) + "-" + hex.substr(8, 4) + "-" + hex.substr(12, 4) + "-" + hex.substr(16, 4) + "-" + hex.substr(20, 12);
}

PluginProcess start_plugin(const std::string& binary, const std::vector<std::string>& extra_args, double wait_s) {
  using Clock = std::chrono::steady_clock;
  PluginProcess p;
  p.port = free_port();
  std::vector<std::string> args{binary, "--address", "127.0.0.1", "--port", std::to_string(p.port)};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  const auto t0 = Clock::now();
  p.pid = fork();
  if (p.pid == 0) {
    std::vector<char*> cargs;
    for (auto& s : args) cargs.push_back(s.data());
    cargs.push_back(nullptr);
    execv(binary.c_str(), cargs.data());
    std::perror("cannot start the plugin");
    _exit(127);
  }
  bool up = false;
  while (!up && std::chrono::duration<double>(Clock::now() - t0).count() < wait_s) {
    up = can_connect(p.port);
    if (!up) {
      int st = 0;
      if (waitpid(p.pid, &st, WNOHANG) == p.pid) {
        p.exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }
  p.listen_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!up) {
    if (!p.exited) {
      kill(p.pid, SIGKILL);
      waitpid(p.pid, nullptr, 0);
    }
    p.pid = -1;
  }
  return p;
}

void stop_plugin(PluginProcess& plugin) {
  if (plugin.pid <= 0) return;
  kill(plugin.pid, SIGTERM);
  waitpid(plugin.pid, nullptr, 0);
  plugin.pid = -1;
}

bool running(PluginProcess& plugin) {
  if (plugin.pid <= 0) return false;
  int st = 0;
  if (waitpid(plugin.pid, &st, WNOHANG) == plugin.pid) {
    plugin.pid = -1;
    plugin.exited = true;
    return false;
  }
  return true;
}

long resident_kb(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/status", pid));
  for (std::string line; std::getline(in, line);)
    if (line.starts_with("VmRSS:")) return std::atol(line.c_str() + 6);
  return -1;
}

}  // namespace maam::host
