#pragma once
// Replaces the global operator new/delete with versions that count allocations, so tests can
// assert that a hot path (a job's Run(), a decoder) never touches the heap.
// Include this header from exactly ONE source file of a test binary.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace mocap::test {
inline std::atomic<std::size_t> g_allocation_count{0};

inline std::size_t allocation_count() { return g_allocation_count.load(); }

inline void* counted_allocation(std::size_t size) {
  g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  if (void* memory = std::malloc(size == 0 ? 1 : size)) return memory;
  throw std::bad_alloc();
}
}  // namespace mocap::test

void* operator new(std::size_t size) { return mocap::test::counted_allocation(size); }
void* operator new[](std::size_t size) { return mocap::test::counted_allocation(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  mocap::test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete[](void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t) noexcept { std::free(memory); }
