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

namespace navbridge::bridge::graph_build_internal {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();

inline unsigned threadCount(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return threads;
}

// Runs fn(k) for k in [0, n) on `threads` threads; work items are independent, so the result
// does not depend on the thread count. Progress goes through one mutex, about 200 times a run.
template <typename F>
void parallelFor(std::size_t n, unsigned threads, const char* stage,
                 const GraphBuildProgress& progress, F&& fn) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const std::size_t every = std::max<std::size_t>(1, n / 200);
  auto work = [&] {
    for (std::size_t k = next++; k < n; k = next++) {
      fn(k);
      const std::size_t d = ++done;
      if (progress && (d % every == 0 || d == n)) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(stage, d, n);
      }
    }
  };
  const unsigned t =
      std::min<unsigned>(threadCount(threads), static_cast<unsigned>(std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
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
