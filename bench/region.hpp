// Measurement regions for the cost programs in bench/: the code between begin() and end()
// is what is counted, by callgrind natively (collection toggled, valgrind's client
// request when <valgrind/callgrind.h> is installed; a no-op outside valgrind) and by
// bench/insn_count.c under qemu-aarch64 (it watches the two empty marker functions).
#pragma once

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define TVP_BENCH_TOGGLE() CALLGRIND_TOGGLE_COLLECT
#else
#define TVP_BENCH_TOGGLE() ((void)0)
#endif

extern "C" {
// Not inlined and not removed: the qemu plugin finds them by their symbol.
__attribute__((noinline, used)) inline void tvp_bench_region_begin() { asm volatile("" ::: "memory"); }
__attribute__((noinline, used)) inline void tvp_bench_region_end() { asm volatile("" ::: "memory"); }
}

namespace tvp::bench {
inline void region_begin() {
  tvp_bench_region_begin();
  TVP_BENCH_TOGGLE();
}
inline void region_end() {
  TVP_BENCH_TOGGLE();
  tvp_bench_region_end();
}
}  // namespace tvp::bench
