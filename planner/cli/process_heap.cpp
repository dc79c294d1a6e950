#include "process_heap.hpp"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace maam::cli {

void use_huge_page_heap() {
  constexpr int kReserve = 1 << 30;  // address space only: pages are touched as they are used
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, kReserve);
  mallopt(M_TRIM_THRESHOLD, kReserve);
  mallopt(M_TOP_PAD, kReserve);
  // Larger than what start-up left at the heap's top, so the heap grows by the reserve now.
  void* first = std::malloc(std::size_t(4) << 20);
  if (!first) return;
  const auto page = std::uintptr_t(2) << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(first) + page - 1) & ~(page - 1);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  std::free(first);
}

}  // namespace maam::cli
