#include "plan/worker_pool.hpp"

namespace maam {
namespace {
thread_local std::size_t t_worker = 0;
}  // namespace

WorkerPool::WorkerPool(std::size_t helpers) {
  for (std::size_t k = 0; k < helpers; ++k) threads_.emplace_back([this, k] { help(k + 1); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

std::size_t WorkerPool::worker() { return t_worker; }

void WorkerPool::run(std::size_t count, const std::function<void(std::size_t)>& body) {
  if (count == 0) return;
  {
    const std::lock_guard lock(mutex_);
    body_ = &body;
    count_ = count, next_ = 0, finished_ = 0;
    error_ = nullptr;
    ++generation_;
  }
  if (!threads_.empty()) wake_.notify_all();
  take_items();
  std::unique_lock lock(mutex_);
  // Helpers still inside take_items may hold the body: wait for them too.
  done_.wait(lock, [&] { return finished_ == count_ && busy_ == 0; });
  body_ = nullptr;
  if (error_) std::rethrow_exception(error_);
}

void WorkerPool::take_items() {
  for (;;) {
    std::size_t k;
    const std::function<void(std::size_t)>* body;
    {
      const std::lock_guard lock(mutex_);
      if (!body_ || next_ >= count_) return;
      k = next_++;
      body = body_;
    }
    try {
      (*body)(k);
    } catch (...) {
      const std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    const std::lock_guard lock(mutex_);
    if (++finished_ == count_) done_.notify_all();
  }
}

void WorkerPool::help(std::size_t index) {
  t_worker = index;
  std::size_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      ++busy_;
    }
    take_items();
    {
      const std::lock_guard lock(mutex_);
      --busy_;
    }
    done_.notify_all();
  }
}

}  // namespace maam
