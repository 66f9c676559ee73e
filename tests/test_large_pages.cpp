// The program's operator new (src/base/large_pages.cpp): large blocks are huge-page mappings, small
// ones malloc's, and both free as they should.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <vector>

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kReplaced = false;  // the sanitizers keep their own operator new
#else
constexpr bool kReplaced = true;
#endif

constexpr std::size_t kMiB = std::size_t(1) << 20;

std::uintptr_t offset_in_huge_page(const void* p) {
  return std::uintptr_t(p) & (2 * kMiB - 1);
}

TEST(LargePages, LargeBlocksAreHugePageMappingsAndSmallOnesAreNot) {
  if (!kReplaced) GTEST_SKIP() << "a sanitizer's operator new";
  for (const std::size_t n : {kMiB / 2, kMiB / 2 + 1, kMiB, 2 * kMiB, 2 * kMiB + 1,
                              2 * kMiB * 7 - 64, 100 * kMiB}) {
    std::unique_ptr<std::uint8_t[]> block(new std::uint8_t[n]);
    EXPECT_EQ(offset_in_huge_page(block.get()), 64u) << n;
    std::memset(block.get(), 0xab, n);  // every byte is the block's
    EXPECT_EQ(block[n - 1], 0xab);
  }
  // Below the threshold: malloc's, at whatever offset it chooses; freed by free().
  for (int i = 0; i < 1000; ++i) {
    std::vector<int> small(std::size_t(1) << (i % 17));  // up to 256 KiB
    small.back() = i;
    EXPECT_EQ(small.back(), i);
  }
}

TEST(LargePages, AlignedAndNothrowFormsKeepTheirContracts) {
  // Small blocks (malloc's own alignment is only 16) and large ones (the mappings').
  for (const std::size_t n : {std::size_t(1), std::size_t(64), std::size_t(1000), 8 * kMiB})
    for (const std::size_t align : {32u, 64u, 128u, 4096u}) {
      void* p = ::operator new(n, std::align_val_t(align));
      EXPECT_EQ(std::uintptr_t(p) % align, 0u) << n << " bytes aligned to " << align;
      std::memset(p, 1, n);
      ::operator delete(p, std::align_val_t(align));
    }
  // What the frame loop does: a vector of cache-line-aligned per-thread counters.
  struct alignas(64) PerThread {
    double seconds[4];
  };
  for (std::size_t threads = 1; threads <= 16; ++threads) {
    const std::vector<PerThread> spent(threads);
    EXPECT_EQ(std::uintptr_t(spent.data()) % 64, 0u) << threads;
  }
  // More than the address space: nullptr from the nothrow form, bad_alloc from the other.
  // (A sanitizer's allocator aborts on such a size instead, as the sanitizer run asks it to.)
  if (!kReplaced) return;
  const std::size_t absurd = std::numeric_limits<std::size_t>::max() / 2;
  EXPECT_EQ(::operator new(absurd, std::nothrow), nullptr);
  EXPECT_THROW(::operator delete(::operator new(absurd)), std::bad_alloc);
}

TEST(LargePages, AVectorGrowingThroughTheThresholdKeepsItsElements) {
  std::vector<std::uint32_t> v;
  for (std::uint32_t i = 0; i < (32u << 20) / 4; ++i) v.push_back(i);  // 1 KiB → 32 MiB
  for (std::uint32_t i = 0; i < v.size(); i += 4099) ASSERT_EQ(v[i], i);
}

}  // namespace
