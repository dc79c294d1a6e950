#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <vector>

#include "plan/worker_pool.hpp"

namespace maam {
namespace {

TEST(WorkerPool, RunsEveryItemOnceAcrossBatches) {
  WorkerPool pool(2);
  for (std::size_t count : {0u, 1u, 7u, 300u, 5u}) {
    std::vector<std::atomic<int>> runs(count);
    std::mutex m;
    std::set<std::size_t> workers;
    pool.run(count, [&](std::size_t k) {
      runs[k].fetch_add(1);
      const std::lock_guard lock(m);
      workers.insert(WorkerPool::worker());
    });
    for (std::size_t k = 0; k < count; ++k) EXPECT_EQ(runs[k].load(), 1) << "item " << k << " of " << count;
    for (const std::size_t w : workers) EXPECT_LE(w, 2u);
  }
  EXPECT_EQ(WorkerPool::worker(), 0u);  // the caller's thread
}

TEST(WorkerPool, HandsTheFirstExceptionToTheCallerAndStaysUsable) {
  WorkerPool pool(1);
  std::atomic<int> done{0};
  EXPECT_THROW(pool.run(50,
                        [&](std::size_t k) {
                          if (k == 17) throw std::runtime_error("item 17");
                          done.fetch_add(1);
                        }),
               std::runtime_error);
  EXPECT_EQ(done.load(), 49);  // the others still ran
  int after = 0;
  pool.run(3, [&](std::size_t) { ++after; });  // may all run here or there: only the count is checked
  EXPECT_EQ(after, 3);
}

}  // namespace
}  // namespace maam
