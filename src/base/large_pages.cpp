// Large allocations on transparent huge pages: the program's (and the tests' and the bench's)
// global operator new, for blocks of kLargeBlock (512 KiB) and more.
//
// Why: the first touch of a fresh page is a page fault, and on a virtual machine a 4 KiB fault
// costs ~13 µs — 256 MiB first touched took 0.8–1.0 s here, the same memory as 2 MiB pages
// 0.02–0.3 s (measured by mapping, touching and unmapping it). A 4M-triangle scene's set-up
// first touches ~1 GiB (the mesh, its prepared copy, normals, the BVH's inputs): its page
// faults were a third of its time to image. glibc's malloc maps such blocks with 4 KiB pages
// (and madvises huge pages only under GLIBC_TUNABLES=glibc.malloc.hugetlb=1, which a program
// cannot set for itself); Embree already maps its BVH this way.
//
// A large block is its own mapping, 2 MiB-aligned, advised MADV_HUGEPAGE, its header in the
// first 64 bytes; what is returned is 64 bytes in. operator delete recognises a large block by
// that offset and the header (a magic word and the mapping's own address), and unmaps it;
// anything else goes to free(). Sanitizer builds keep the sanitizers' own operator new.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SHADELAB_LARGE_PAGES 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define SHADELAB_LARGE_PAGES 0
#endif
#endif
#ifndef SHADELAB_LARGE_PAGES
#define SHADELAB_LARGE_PAGES 1
#endif

#if SHADELAB_LARGE_PAGES

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace {

constexpr std::size_t kHugePage = std::size_t(2) << 20;
// From 512 KiB: its first touch is one fault instead of 128 or more (a 1.4 MB block: 3.2 ms on
// 4 KiB pages, 0.3 ms here), and it wastes less than three quarters of its page. Against a
// 1 MiB threshold, a 1080p still of a 52k- or 75k-triangle scan ran 1.11–1.14× faster as a
// whole process at the same peak; 256 KiB gained no more and raised a small frame's peak by
// 10 MiB (the bunny's load and prepare), 128 KiB by more.
constexpr std::size_t kLargeBlock = std::size_t(1) << 19;
constexpr std::size_t kHeader = 64;  // keeps the block 64-byte aligned (a cache line)
constexpr std::uint64_t kMagic = 0x736c2d6c61726765ull;  // "sl-large"

struct Header {
  std::uint64_t magic;
  void* mapping;
  std::size_t mapped;
};

// A mapping of at least n + kHeader bytes starting on a 2 MiB boundary, or nullptr.
void* map_large(std::size_t n) {
  if (n > SIZE_MAX - kHeader - 2 * kHugePage) return nullptr;
  const std::size_t size = (n + kHeader + kHugePage - 1) / kHugePage * kHugePage;
  // Mapped with a huge page's slack, then trimmed to the aligned part.
  void* raw = ::mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (raw == MAP_FAILED) return nullptr;
  const std::uintptr_t at = std::uintptr_t(raw), start = (at + kHugePage - 1) & ~(kHugePage - 1);
  if (start > at) ::munmap(raw, start - at);
  if (const std::size_t tail = at + kHugePage - start; tail > 0)
    ::munmap(reinterpret_cast<void*>(start + size), tail);
  void* mapping = reinterpret_cast<void*>(start);
  ::madvise(mapping, size, MADV_HUGEPAGE);  // a hint: without huge pages it still works
  *static_cast<Header*>(mapping) = Header{kMagic, mapping, size};
  return static_cast<char*>(mapping) + kHeader;
}

// The header of a large block, or nullptr for anything malloc gave.
const Header* large_header(void* p) {
  const std::uintptr_t at = std::uintptr_t(p);
  if ((at & (kHugePage - 1)) != kHeader) return nullptr;  // never a large block
  // A malloc'd block at this offset has readable heap memory before it (malloc's chunk
  // headers); only a large block's header holds the magic word and its own address.
  const Header* h = reinterpret_cast<const Header*>(at - kHeader);
  return h->magic == kMagic && h->mapping == h ? h : nullptr;
}

// `get()` until it gives memory, calling the new-handler between tries, as operator new does.
template <class Get>
void* with_new_handler(Get get) {
  for (;;) {
    if (void* p = get()) return p;
    const std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

void* allocate(std::size_t n) {
  return with_new_handler(
      [n] { return n >= kLargeBlock ? map_large(n) : std::malloc(n == 0 ? 1 : n); });
}

// Aligned to `align` (a power of two): malloc's blocks are aligned to max_align_t (16 bytes),
// large blocks to 64; anything more is aligned_alloc's.
void* allocate_aligned(std::size_t n, std::size_t align) {
  if (align <= alignof(std::max_align_t)) return allocate(n);
  if (align <= kHeader && n >= kLargeBlock) return with_new_handler([n] { return map_large(n); });
  return with_new_handler(
      [n, align] { return std::aligned_alloc(align, (n + align - 1) / align * align); });
}

void release(void* p) noexcept {
  if (!p) return;
  if (const Header* h = large_header(p)) {
    ::munmap(h->mapping, h->mapped);
    return;
  }
  std::free(p);
}

}  // namespace

void* operator new(std::size_t n) {
  return allocate(n);
}
void* operator new[](std::size_t n) {
  return allocate(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return allocate_aligned(n, std::size_t(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return allocate_aligned(n, std::size_t(a));
}
void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}

#endif  // SHADELAB_LARGE_PAGES
