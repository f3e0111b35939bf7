#include <sbv/util/heap.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

namespace sbv {

// Freed memory stays with the process for the next frame and render:
// the planes of an image (megabytes each) and the per-frame lists of
// fragments and exact pairs (hundreds of megabytes at 512 x 512) are
// allocated and freed many times per frame, and a page handed back to the
// system costs a fault (microseconds on virtual machines) when it comes
// back. Every block comes from one heap (no block of its own mapped, which
// glibc does above 32 MiB whatever the threshold, and no per-thread
// arenas, whose heaps are trimmed), and the heap is not trimmed. On the
// 4-frame flythrough at 512 x 512 this halves the page faults (about 0.72
// M to 0.37 M, the peak touched once) at a peak 13-19 % higher (1.37 to
// 1.55-1.62 GB), for 15 % of the run time.
void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
}

// The heap's first touch in pages of 2 MiB where the kernel gives them on
// request (transparent huge pages in "madvise" mode, Debian's default):
// the heap is grown once by up to 1.75 GiB (a quarter of the memory at
// most; address space only, nothing is touched), marked MADV_HUGEPAGE and
// freed back to its top, where it stays (keep_freed_memory: no trim below
// 2 GiB), so that later blocks are carved from it. What glibc's tunable
// glibc.malloc.hugetlb=1 does, which cannot be set from inside the process.
// On the 4-frame flythrough at 512 x 512 the page faults fall from about
// 0.36 M to 6 k, the peak unchanged. Where the heap cannot grow, or the
// kernel has no such pages, nothing changes.
// Under an address-space limit (ulimit -v) the heap is not grown: 1.75 GiB
// of a 2 GB limit left Embree no room for its thread pools.
void back_heap_with_huge_pages() {
  struct rlimit as {};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) return;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return;
  const size_t bytes = std::min<size_t>(size_t(7) << 28, size_t(pages) / 4 * size_t(page));
  char* block = static_cast<char*>(std::malloc(bytes));
  if (!block) return;
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(block) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(block) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  std::free(block);
}

}  // namespace sbv
