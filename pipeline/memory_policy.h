// How the process allocates tensor memory on the CPU.
#pragma once

#include <cstddef>

namespace tistsl::pipeline {

// Installs a caching allocator for CPU tensors of 64 KiB and more: blocks are mapped once, with
// transparent huge pages, and reused for later tensors of the same size instead of being
// returned to the kernel. With glibc's default every such tensor is a fresh mapping whose pages
// fault in, zeroed, on first touch; the network allocates hundreds of them per frame, which
// costs more than the convolutions at high resolution (measured on 2 cores: 1024x1280 82 s ->
// 25 s per frame; 256x320 1.58 s -> 1.3 s). The cache keeps the resident set near the peak of
// live tensors (1.125x it plus 128 MiB). Other large allocations (oneDNN's scratchpads) stay on
// glibc's heap rather than in fresh mappings. TISTSL_ALLOCATOR=system in the environment keeps
// LibTorch's allocator and glibc's defaults.
// Call once at start-up, before any work; not thread-safe. Allocation itself is thread-safe.
void install_caching_allocator();

// Bytes held by the cache in blocks not in use (for reports and tests).
std::size_t cached_free_bytes();

}  // namespace tistsl::pipeline
