#pragma once
// The co-simulation's live cutters across MPI ranks (docs/COUPLING.md §10, "MPI"): live cutter
// k runs on rank k mod ranks; rank 0 integrates the string and holds a RemoteCutter for each
// cutter of another rank, which forwards the interval commands and brings the responses back.
// Only rank 0's main thread talks MPI (coupling_mpi.hpp). Messages are dem/state_io.hpp blobs;
// the numbers travel as raw doubles, so the result does not depend on the rank count.
#include "drillsim/coupling/cosim.hpp"

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace drillsim::app {

/// The rank that runs live cutter k.
int cosim_rank_of(std::size_t k, int ranks);

/// Rank 0's stand-in for live cutter k on `rank`. Its destructor releases the cutter on the
/// other rank.
std::unique_ptr<coupling::LiveCutter> remote_cutter(int rank, std::size_t k);
/// Wait for the set-up report of a remote_cutter (throws RunError with the rank's failure).
void await_remote_setup(coupling::LiveCutter& c);

/// Ranks > 0: report the set-up of this rank's cutters (or `setup_error` for each, when it
/// failed), then run what rank 0 asks of them until it releases every one of them. Returns
/// the first failure message of a cutter ("" when none failed).
std::string serve_cutters(std::vector<std::pair<std::size_t, std::unique_ptr<coupling::LiveCutter>>>& mine,
                          const std::string& setup_error);

}  // namespace drillsim::app
