// The allocator of the large per-frame arrays: the framebuffer and each thread's tile scratch.
#pragma once

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace shadelab {

// An allocator aligned to a cache line, which leaves a value made without arguments
// uninitialised: a vector of floats sized by it is not zero-filled, so that the thread that will
// use an array (a framebuffer row, a tile's scratch) is the one that first touches it
// (FrameBuffers::prepare), and vector stores never split a line.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kAlign); }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const noexcept {
    return true;
  }
  template <class U>
  bool operator!=(const CacheLineAllocator<U>&) const noexcept {
    return false;
  }
};
template <class T>
using AlignedVector = std::vector<T, CacheLineAllocator<T>>;

}  // namespace shadelab
