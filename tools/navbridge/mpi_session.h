#pragma once

// MPI for `--mpi` runs: one session per process, started only when asked for, so the program
// runs without mpirun (and builds without MPI, where `--mpi` is an input error).

namespace navbridge::tools {

class MpiSession {
 public:
  /// MPI_Init; throws InputError when the program was built without MPI.
  MpiSession();
  /// MPI_Finalize.
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Waits for every rank.
  void barrier() const;
  /// Ends every rank (a failed rank must not leave the others waiting at a barrier).
  [[noreturn]] void abort(int status) const;

  static bool available();

 private:
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace navbridge::tools
