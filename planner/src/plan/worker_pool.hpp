// A few threads kept for the planner's batches of collision checks: a batch is a handful of
// checks of some microseconds each, too short to start threads for.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace maam {

class WorkerPool {
 public:
  //! `helpers` threads beside the caller's.
  explicit WorkerPool(std::size_t helpers);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  //! body(0), ..., body(count - 1), spread over the caller and the helpers; returns when all are
  //! done, rethrowing the first exception one threw.
  void run(std::size_t count, const std::function<void(std::size_t)>& body);
  //! Inside body: 0 on the calling thread, 1 + k on helper k.
  static std::size_t worker();

 private:
  void help(std::size_t index);
  void take_items();

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(std::size_t)>* body_ = nullptr;
  std::size_t count_ = 0, next_ = 0, finished_ = 0, generation_ = 0, busy_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace maam
