// TISTSL_VECTOR_CLONES: a function compiled for AVX-512, AVX2 + FMA and baseline x86-64, the
// variant picked at load time for the CPU that runs it. The project builds for baseline x86-64,
// whose SSE2 ran our hand-written loops at a third of the AVX2 rate. Internal to model/; empty
// where GCC's target_clones is unavailable.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define TISTSL_VECTOR_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define TISTSL_VECTOR_CLONES
#endif
