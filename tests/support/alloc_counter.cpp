// The replacement global allocation functions behind AllocCounter. They
// allocate with malloc / aligned_alloc and free with free, so they need not
// know which form allocated a block.
#include "support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace robotenis::test {
namespace {

std::atomic<bool> g_armed{false};
std::atomic<bool> g_trap{false};
std::atomic<std::uint64_t> g_count{0};
std::atomic<std::uint64_t> g_bytes{0};
std::atomic<std::uint64_t> g_frees{0};

void note_alloc(std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) {
    if (g_trap.load(std::memory_order_relaxed)) {
      std::abort();
    }
    g_count.fetch_add(1, std::memory_order_relaxed);
    g_bytes.fetch_add(size, std::memory_order_relaxed);
  }
}

void note_free(void* p) {
  if (p != nullptr && g_armed.load(std::memory_order_relaxed)) {
    g_frees.fetch_add(1, std::memory_order_relaxed);
  }
}

void* alloc_plain(std::size_t size) {
  note_alloc(size);
  return std::malloc(size == 0 ? 1 : size);
}

void* alloc_aligned(std::size_t size, std::align_val_t align) {
  note_alloc(size);
  const auto a = static_cast<std::size_t>(align);
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t rounded = size == 0 ? a : (size + a - 1) / a * a;
  return std::aligned_alloc(a, rounded);
}

[[noreturn]] void out_of_memory() {
#if defined(__cpp_exceptions)
  throw std::bad_alloc();
#else
  std::abort();
#endif
}

void* alloc_or_throw(std::size_t size) {
  void* p = alloc_plain(size);
  if (p == nullptr) {
    out_of_memory();
  }
  return p;
}

void* alloc_aligned_or_throw(std::size_t size, std::align_val_t align) {
  void* p = alloc_aligned(size, align);
  if (p == nullptr) {
    out_of_memory();
  }
  return p;
}

void release(void* p) noexcept {
  note_free(p);
  std::free(p);
}

}  // namespace

void AllocCounter::arm() {
  g_armed.store(false, std::memory_order_seq_cst);
  g_count.store(0, std::memory_order_seq_cst);
  g_bytes.store(0, std::memory_order_seq_cst);
  g_frees.store(0, std::memory_order_seq_cst);
  g_armed.store(true, std::memory_order_seq_cst);
}

void AllocCounter::disarm() { g_armed.store(false, std::memory_order_seq_cst); }
bool AllocCounter::armed() { return g_armed.load(std::memory_order_seq_cst); }
std::uint64_t AllocCounter::count() { return g_count.load(std::memory_order_seq_cst); }
std::uint64_t AllocCounter::bytes() { return g_bytes.load(std::memory_order_seq_cst); }
std::uint64_t AllocCounter::frees() { return g_frees.load(std::memory_order_seq_cst); }
void AllocCounter::set_trap(bool on) { g_trap.store(on, std::memory_order_seq_cst); }

}  // namespace robotenis::test

using robotenis::test::alloc_aligned;
using robotenis::test::alloc_aligned_or_throw;
using robotenis::test::alloc_or_throw;
using robotenis::test::alloc_plain;
using robotenis::test::release;

// Plain, array and nothrow forms.
void* operator new(std::size_t size) { return alloc_or_throw(size); }
void* operator new[](std::size_t size) { return alloc_or_throw(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return alloc_plain(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return alloc_plain(size); }
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { release(p); }

// Aligned forms (over-aligned types, C++17).
void* operator new(std::size_t size, std::align_val_t a) { return alloc_aligned_or_throw(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return alloc_aligned_or_throw(size, a); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return alloc_aligned(size, a);
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return alloc_aligned(size, a);
}
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { release(p); }

// CppUTest's file/line forms: its headers turn `new` into `new(__FILE__, __LINE__)`
// in test files, and its library allocates with them. Replacing them too keeps
// every allocation counted and every block freed by the function that matches.
void* operator new(std::size_t size, const char*, std::size_t) { return alloc_or_throw(size); }
void* operator new[](std::size_t size, const char*, std::size_t) { return alloc_or_throw(size); }
void operator delete(void* p, const char*, std::size_t) noexcept { release(p); }
void operator delete[](void* p, const char*, std::size_t) noexcept { release(p); }
