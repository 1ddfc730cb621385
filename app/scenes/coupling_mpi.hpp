#pragma once
// The little MPI the force_map sweep needs (rank 0 decides and merges; the others run their
// share), compiled to a one-process world when the build has no MPI. MPI is only initialised
// when the process was started by an MPI launcher (mpirun sets OMPI_COMM_WORLD_SIZE / PMI_SIZE /
// PMIX_RANK), so ordinary runs never touch it; it is finalised at exit. Only the main thread
// calls MPI (MPI_THREAD_FUNNELED).
#include <cstddef>
#include <string>
#include <vector>

namespace drillsim::app::mpi {

struct World {
  int rank = 0, size = 1;
  bool active = false;  ///< MPI is initialised (an MPI launch of an MPI build)
};

bool built_with_mpi();
/// True when an MPI launcher started this process (environment), whether or not MPI is built.
bool launched_by_mpi();
/// Initialise on first use (see above); a one-process world otherwise.
World world();

void barrier();
void bcast(std::string& s, int root = 0);
void bcast(std::vector<double>& v, int root = 0);
/// Variable-length arrays of every rank at root (rank order); empty on the other ranks.
std::vector<std::vector<double>> gather(const std::vector<double>& mine, int root = 0);
/// Logical OR of a flag over all ranks.
bool any(bool flag);
/// Point to point: bytes to rank `to` with a tag; receive from rank `from` with a tag (or any
/// tag: kAnyTag), returning the tag it came with. Blocking. Message order between two ranks is
/// kept (MPI's non-overtaking rule).
inline constexpr int kAnyTag = -1;
void send(const std::string& bytes, int to, int tag);
int recv(std::string& bytes, int from, int tag);

}  // namespace drillsim::app::mpi
