#include "agent/marval/threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>

namespace navbridge::agent::marval {

bool setComputeThreads(int torch_threads, int blas_threads) {
  torch::set_num_threads(std::max(1, torch_threads));
  // OpenBLAS is reached through libblas.so.3 (Debian's alternatives); its setter is looked up
  // rather than linked so that another BLAS is left alone.
  using SetThreads = void (*)(int);
  auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set == nullptr) return false;
  set(std::max(1, blas_threads));
  return true;
}

}  // namespace navbridge::agent::marval
