#include "coupling_mpi.hpp"

#include <cstdlib>
#include <limits>
#include <string>
#include <mutex>
#include <stdexcept>

#ifdef DRILLSIM_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only (no deprecated C++ bindings to link)
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace drillsim::app::mpi {

bool built_with_mpi() {
#ifdef DRILLSIM_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

#ifdef DRILLSIM_HAVE_MPI
namespace {
World g_world;
std::once_flag g_once;
void finalize() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}
}  // namespace

World world() {
  std::call_once(g_once, [] {
    if (!launched_by_mpi()) return;
    int provided = 0;
    check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    std::atexit(finalize);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_world.size);
    g_world.active = true;
  });
  return g_world;
}

void barrier() {
  if (world().active) check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
}

void bcast(std::string& s, int root) {
  if (!world().active) return;
  long long n = static_cast<long long>(s.size());
  check(MPI_Bcast(&n, 1, MPI_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
  s.resize(static_cast<std::size_t>(n));
  if (n > 0) check(MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, root, MPI_COMM_WORLD), "MPI_Bcast");
}

void bcast(std::vector<double>& v, int root) {
  if (!world().active) return;
  long long n = static_cast<long long>(v.size());
  check(MPI_Bcast(&n, 1, MPI_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
  v.resize(static_cast<std::size_t>(n));
  if (n > 0) check(MPI_Bcast(v.data(), static_cast<int>(n), MPI_DOUBLE, root, MPI_COMM_WORLD), "MPI_Bcast");
}

std::vector<std::vector<double>> gather(const std::vector<double>& mine, int root) {
  const World w = world();
  if (!w.active) return {mine};
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(w.size)), displs(counts.size());
  check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD), "MPI_Gather");
  std::vector<double> all;
  if (w.rank == root) {
    int total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
      displs[r] = total;
      total += counts[r];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  check(MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, root,
                    MPI_COMM_WORLD),
        "MPI_Gatherv");
  std::vector<std::vector<double>> out;
  if (w.rank == root)
    for (std::size_t r = 0; r < counts.size(); ++r)
      out.emplace_back(all.begin() + displs[r], all.begin() + displs[r] + counts[r]);
  return out;
}

bool any(bool flag) {
  if (!world().active) return flag;
  int f = flag ? 1 : 0, g = 0;
  check(MPI_Allreduce(&f, &g, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce");
  return g != 0;
}

void send(const std::string& bytes, int to, int tag) {
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("MPI: a message of " + std::to_string(bytes.size()) + " bytes is too long");
  check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD), "MPI_Send");
}

int recv(std::string& bytes, int from, int tag) {
  MPI_Status st;
  check(MPI_Probe(from, tag == kAnyTag ? MPI_ANY_TAG : tag, MPI_COMM_WORLD, &st), "MPI_Probe");
  int n = 0;
  check(MPI_Get_count(&st, MPI_BYTE, &n), "MPI_Get_count");
  bytes.resize(static_cast<std::size_t>(n));
  check(MPI_Recv(bytes.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  return st.MPI_TAG;
}

#else
World world() { return {}; }
void send(const std::string&, int, int) { throw std::logic_error("MPI send in a build without MPI"); }
int recv(std::string&, int, int) { throw std::logic_error("MPI recv in a build without MPI"); }
void barrier() {}
void bcast(std::string&, int) {}
void bcast(std::vector<double>&, int) {}
std::vector<std::vector<double>> gather(const std::vector<double>& mine, int) { return {mine}; }
bool any(bool flag) { return flag; }
#endif

}  // namespace drillsim::app::mpi
