#include "tools/navbridge/mpi_session.h"

#include <cstdlib>

#include "sim/core/error.h"

#ifdef NAVBRIDGE_WITH_MPI
#include <mpi.h>
#endif

namespace navbridge::tools {

#ifdef NAVBRIDGE_WITH_MPI

bool MpiSession::available() { return true; }

MpiSession::MpiSession() {
  MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::barrier() const { MPI_Barrier(MPI_COMM_WORLD); }

void MpiSession::abort(int status) const {
  MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

#else

bool MpiSession::available() { return false; }

MpiSession::MpiSession() {
  throw InputError("--mpi", "",
                   "this navbridge was built without MPI (install libopenmpi-dev and rebuild)");
}

MpiSession::~MpiSession() = default;

void MpiSession::barrier() const {}

void MpiSession::abort(int status) const { std::exit(status); }

#endif

}  // namespace navbridge::tools
