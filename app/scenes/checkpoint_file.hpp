#pragma once
// Checkpoint files of long runs (docs/FILE_SAFETY.md "Checkpoints"): a short text header
//   drillsim checkpoint v1
//   kind <what wrote it>            e.g. cosim
//   fingerprint <hex>               what decides the numbers (the scene's tables and inputs)
//   progress <text>                 e.g. "120 of 400 intervals, t = 0.012 s" (for messages)
//   payload_bytes <N>
//   checksum_fnv1a64 <hex>          of the payload
//   <empty line>
// then the payload (the scene's binary state). Written as PATH.tmp, fsync'ed, renamed over
// PATH and the directory fsync'ed: PATH is always a complete earlier or the new checkpoint,
// also after a kill or a full disk. A file that is torn (shorter or longer than its header
// says), damaged (checksum) or of another case (fingerprint) is refused, never read half.
#include <optional>
#include <string>

namespace drillsim::app {

struct CheckpointFile {
  std::string kind, fingerprint, progress, payload;
};

/// Write atomically; "" or the reason it failed (the previous checkpoint at path is then
/// untouched and PATH.tmp removed).
std::string write_checkpoint(const std::string& path, const CheckpointFile& c);

/// Read and verify: nullopt when path does not exist; InputError (exit 2) naming the path when
/// it is not a complete checkpoint of this kind (torn, damaged, another format) or holds
/// another fingerprint (`hint` says what the user can do, e.g. set restart = "fresh").
std::optional<CheckpointFile> read_checkpoint(const std::string& path, const std::string& kind,
                                              const std::string& fingerprint, const std::string& hint);

}  // namespace drillsim::app
