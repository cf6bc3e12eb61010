// A large zero-filled buffer straight from the kernel (anonymous mmap:
// its pages are zero without a memset), with transparent huge pages asked
// for (madvise): a frame's per-PE blocks are tens of megabytes, and faulting
// them in 4 KiB pages was a fifth of a 64^3 frame's host time. Move-only.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

#include <sys/mman.h>

namespace pwsim {

// `bytes` of zeroed anonymous memory, transparent huge pages asked for
// (unless `huge` is false).
inline void* map_huge_pages(size_t bytes, bool huge = true) {
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED)
    throw std::bad_alloc();
  if (huge)
    madvise(p, bytes, MADV_HUGEPAGE); // a hint: without huge pages it still works
  return p;
}

// What a ZeroedBuffer's pages are: huge pages (fewer faults where every
// page is written), or small ones for a sparse buffer (a page no write
// touches costs nothing, and reads of it see the kernel's zero page).
enum class Pages { huge, small };

template <class T> class ZeroedBuffer {
public:
  ZeroedBuffer() = default;
  explicit ZeroedBuffer(size_t count, Pages pages = Pages::huge) : count_(count) {
    if (count == 0)
      return;
    bytes_ = (count * sizeof(T) + huge_page - 1) / huge_page * huge_page;
    data_ = static_cast<T*>(map_huge_pages(bytes_, pages == Pages::huge));
  }
  ZeroedBuffer(ZeroedBuffer&& o) noexcept { swap(o); }
  ZeroedBuffer& operator=(ZeroedBuffer&& o) noexcept {
    ZeroedBuffer tmp(std::move(o));
    swap(tmp);
    return *this;
  }
  ZeroedBuffer(const ZeroedBuffer&) = delete;
  ZeroedBuffer& operator=(const ZeroedBuffer&) = delete;
  ~ZeroedBuffer() {
    if (data_)
      munmap(data_, bytes_);
  }
  T* data() { return data_; }
  size_t size() const { return count_; }

private:
  static constexpr size_t huge_page = size_t{2} << 20;
  void swap(ZeroedBuffer& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(count_, o.count_);
    std::swap(bytes_, o.bytes_);
  }
  T* data_ = nullptr;
  size_t count_ = 0, bytes_ = 0;
};

// A std::vector allocator for a frame's host-side arrays of hundreds of
// megabytes (the VP-order colouring's lists): from `threshold` bytes up the
// memory is mapped with transparent huge pages asked for, as ZeroedBuffer's;
// smaller requests go to the heap.
template <class T> struct HugePageAllocator {
  using value_type = T;
  static constexpr size_t threshold = size_t{4} << 20;
  HugePageAllocator() = default;
  template <class U> HugePageAllocator(const HugePageAllocator<U>&) {}
  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < threshold)
      return std::allocator<T>().allocate(n);
    return static_cast<T*>(map_huge_pages(bytes));
  }
  void deallocate(T* p, size_t n) {
    if (n * sizeof(T) < threshold)
      std::allocator<T>().deallocate(p, n);
    else
      munmap(p, n * sizeof(T));
  }
  bool operator==(const HugePageAllocator&) const = default;
};

// `count` elements of a trivially copyable T from HugePageAllocator, left
// unwritten: for arrays whose every element is written before it is read
// (the colouring's edges and lists), so that their first touch can be
// spread over threads instead of made by one value-initialising pass.
// Move-only.
template <class T> class UnfilledArray {
  static_assert(std::is_trivially_copyable_v<T>);

public:
  explicit UnfilledArray(size_t count)
      : data_(count ? HugePageAllocator<T>().allocate(count) : nullptr), count_(count) {}
  UnfilledArray(UnfilledArray&& o) noexcept
      : data_(std::exchange(o.data_, nullptr)), count_(std::exchange(o.count_, 0)) {}
  UnfilledArray& operator=(UnfilledArray&&) = delete;
  UnfilledArray(const UnfilledArray&) = delete;
  UnfilledArray& operator=(const UnfilledArray&) = delete;
  ~UnfilledArray() {
    if (data_)
      HugePageAllocator<T>().deallocate(data_, count_);
  }
  T* data() { return data_; }
  size_t size() const { return count_; }

private:
  T* data_;
  size_t count_;
};

} // namespace pwsim
