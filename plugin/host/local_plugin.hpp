// Starting a plugin binary as the slicer does: on a free loopback port, then waiting until it
// listens. Shared by maam-host and the plugin's fault tests.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace maam::host {

//! A loopback port nothing listens on now (0 when none can be had).
int free_port();
//! Whether something accepts connections on the loopback port.
bool can_connect(int port);
//! A random version-4-shaped uuid, as the engine's cura-engine-uuid.
std::string random_uuid();

struct PluginProcess {
  pid_t pid = -1;                         //!< -1: not running
  int port = 0;
  double listen_ms = 0.0;                 //!< from the start until it accepted a connection
  bool exited = false;                    //!< it ended before listening
};

//! Runs `binary --address 127.0.0.1 --port N extra_args...` and waits up to `wait_s` for it to
//! listen; when it does not, it is killed and the result's pid is -1.
PluginProcess start_plugin(const std::string& binary, const std::vector<std::string>& extra_args, double wait_s = 10.0);
//! SIGTERM, then waits for it.
void stop_plugin(PluginProcess& plugin);
//! Whether the process is still running (not exited, not a zombie left to reap).
bool running(PluginProcess& plugin);
//! The process's resident memory [kB] (VmRSS in /proc), or -1 when it cannot be read.
long resident_kb(pid_t pid);

}  // namespace maam::host
