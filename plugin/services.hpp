// The services maam-plugin serves on one port: handshake, settings broadcast, postprocess modify
// and the own multiaxis slot, sharing one store of per-slice state.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <filesystem>
#include <memory>

namespace maam::plugin {

class SliceStore;

class PluginServices {
 public:
  //! `call_budget_s`: planning time a postprocess call may take before its chunk is answered unchanged.
  PluginServices(std::filesystem::path profiles_dir, std::chrono::seconds idle_timeout, double call_budget_s);
  ~PluginServices();
  //! Registers every service; the builder must not outlive this object's server.
  void register_on(grpc::ServerBuilder& builder);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace maam::plugin
