#pragma once

// Helpers shared by the parts of the graph builder (graph_build.cpp, graph_build_grid.cpp,
// graph_build_edges.cpp). Internal: not installed, not for other libraries.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <limits>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

#include "bridge/authoring/graph_build.h"
#include "sim/core/parallel.h"

namespace navbridge::bridge::graph_build_internal {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();

inline unsigned threadCount(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return threads;
}

// Runs fn(k) for k in [0, n) on `threads` threads (sim/core/parallel.h); work items are
// independent, so the result does not depend on the thread count. Progress goes through one
// mutex, about 200 times a run.
template <typename F>
void parallelFor(std::size_t n, unsigned threads, const char* stage,
                 const GraphBuildProgress& progress, F&& fn) {
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const std::size_t every = std::max<std::size_t>(1, n / 200);
  navbridge::parallelFor(n, threadCount(threads), [&](std::size_t k) {
    fn(k);
    const std::size_t d = ++done;
    if (progress && (d % every == 0 || d == n)) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(stage, d, n);
    }
  });
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    return true;
  }
};

}  // namespace navbridge::bridge::graph_build_internal
