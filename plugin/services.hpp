// The services maam-plugin serves on one port: handshake, settings broadcast, postprocess modify
// and the own multiaxis slot, sharing one store of per-slice state.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <filesystem>
#include <memory>

namespace maam::plugin {

class SliceStore;
struct SessionOptions;

class PluginServices {
 public:
  //! `idle_timeout`: a slice's state is dropped after this long without a call.
  PluginServices(const SessionOptions& options, std::chrono::seconds idle_timeout);
  ~PluginServices();
  //! Registers every service; the builder must not outlive this object's server.
  void register_on(grpc::ServerBuilder& builder);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace maam::plugin
