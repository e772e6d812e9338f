#pragma once

// How many threads libtorch's own loops and the BLAS under it use.
//
// Debian's libtorch calls the system BLAS (OpenBLAS with libopenblas0-pthread), which keeps its
// own thread pool beside libtorch's OpenMP one. Left at their defaults both start one thread a
// core, and on two cores the two pools preempt each other: a training step then spends a quarter
// of its time in the kernel (docs/marval.md, "Threads", has the measurements).

namespace navbridge::agent::marval {

/// Sets libtorch's intra-op threads and, when the process's BLAS is OpenBLAS, its threads.
/// Returns whether the BLAS could be set.
bool setComputeThreads(int torch_threads, int blas_threads);

}  // namespace navbridge::agent::marval
