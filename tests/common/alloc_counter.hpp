#pragma once
// Heap allocations made so far by the whole test binary (global operator new is replaced
// in alloc_counter.cpp). Tests take the difference around the code that must not allocate.
long tvp_test_allocation_count() noexcept;
