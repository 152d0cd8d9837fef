// Counts heap allocations, to prove that a loop does not allocate.
//
// alloc_counter.cpp replaces every global operator new and delete (plain,
// array, nothrow, aligned, sized, and CppUTest's file/line variants), so
// every `new` in the binary - test code, firmware, the standard library -
// goes through it. While the counter is armed it counts the calls.
//
// Use it by linking the CMake target `robotenis_alloc_counter` (an object
// library, so its definitions come before CppUTest's and replace them).
// CppUTest's own leak detector then sees no allocation, which switches it off
// for that binary: the binary trades leak detection for allocation counting.
//
//   robotenis::test::AllocCounter::arm();
//   for (...) { (void)scheduler.tick(); }
//   robotenis::test::AllocCounter::disarm();
//   CHECK_EQUAL(0U, robotenis::test::AllocCounter::count());
//
// Counting is process-wide (all threads) and thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>

namespace robotenis::test {

class AllocCounter {
 public:
  /// Zeroes the counts and starts counting.
  static void arm();
  /// Stops counting; the counts stay readable.
  static void disarm();
  static bool armed();

  /// operator new calls (of any kind) while armed, failed ones included.
  static std::uint64_t count();
  /// Bytes requested by those calls.
  static std::uint64_t bytes();
  /// operator delete calls with a non-null pointer while armed.
  static std::uint64_t frees();

  /// When set, an allocation while armed calls std::abort(), so that a
  /// debugger shows where it came from. Off by default.
  static void set_trap(bool on);
};

/// Arms the counter for the lifetime of the scope.
class AllocScope {
 public:
  AllocScope() { AllocCounter::arm(); }
  ~AllocScope() { AllocCounter::disarm(); }
  AllocScope(const AllocScope&) = delete;
  AllocScope& operator=(const AllocScope&) = delete;

  std::uint64_t count() const { return AllocCounter::count(); }
};

}  // namespace robotenis::test
