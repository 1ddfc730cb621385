// Checkpoint files: atomic write, verified read (checkpoint_file.hpp).
#include "checkpoint_file.hpp"

#include "drillsim/app/case.hpp"
#include "drillsim/coupling/sweep.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace drillsim::app {

namespace fs = std::filesystem;

namespace {
constexpr const char* kMagic = "drillsim checkpoint v1";

std::string header(const CheckpointFile& c) {
  std::ostringstream h;
  h << kMagic << "\n"
    << "kind " << c.kind << "\n"
    << "fingerprint " << c.fingerprint << "\n"
    << "progress " << c.progress << "\n"
    << "payload_bytes " << c.payload.size() << "\n"
    << "checksum_fnv1a64 " << coupling::hex64(coupling::fnv1a64(c.payload)) << "\n\n";
  return h.str();
}

std::string write_all(int fd, const std::string& s, const std::string& path) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return "cannot write " + path + ": " + std::strerror(errno);
    }
    done += static_cast<std::size_t>(n);
  }
  return "";
}
}  // namespace

std::string write_checkpoint(const std::string& path, const CheckpointFile& c) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create " + tmp + ": " + std::strerror(errno);
  std::string err = write_all(fd, header(c), tmp);
  if (err.empty()) err = write_all(fd, c.payload, tmp);
  if (err.empty() && ::fsync(fd) != 0) err = "cannot sync " + tmp + ": " + std::strerror(errno);
  if (::close(fd) != 0 && err.empty()) err = "cannot close " + tmp + ": " + std::strerror(errno);
  std::error_code ec;
  if (err.empty()) {
    fs::rename(tmp, path, ec);
    if (ec) err = "cannot rename " + tmp + " to " + path + ": " + ec.message();
  }
  if (!err.empty()) {
    fs::remove(tmp, ec);
    return err;
  }
  // The rename reaches the disk with the directory.
  const std::string dir = fs::absolute(path).parent_path().string();
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return "";
}

std::optional<CheckpointFile> read_checkpoint(const std::string& path, const std::string& kind,
                                              const std::string& fingerprint, const std::string& hint) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  auto fail = [&](const std::string& why) -> InputError {
    return InputError(path + ": " + why + ": " + hint);
  };
  if (!fs::is_regular_file(path, ec)) throw fail("is not a checkpoint file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw fail("cannot be read");
  CheckpointFile c;
  std::string line, bytes, sum;
  auto field = [&](const char* key, std::string& v) {
    if (!std::getline(in, line) || line.rfind(std::string(key) + " ", 0) != 0)
      throw fail(std::string("is not a complete drillsim checkpoint (no '") + key + "' line in its header)");
    v = line.substr(std::strlen(key) + 1);
  };
  if (!std::getline(in, line) || line != kMagic) throw fail("is not a drillsim checkpoint (or one of another format version)");
  field("kind", c.kind);
  field("fingerprint", c.fingerprint);
  field("progress", c.progress);
  field("payload_bytes", bytes);
  field("checksum_fnv1a64", sum);
  if (!std::getline(in, line) || !line.empty()) throw fail("is not a complete drillsim checkpoint (damaged header)");
  if (c.kind != kind) throw fail("is a checkpoint of '" + c.kind + "', not of '" + kind + "'");
  std::size_t n = 0;
  try {
    std::size_t used = 0;
    n = std::stoull(bytes, &used);
    if (used != bytes.size()) throw std::invalid_argument(bytes);
  } catch (const std::exception&) {
    throw fail("is damaged (payload_bytes '" + bytes + "')");
  }
  const auto start = in.tellg();
  const auto size = fs::file_size(path, ec);
  if (ec || start < 0) throw fail("cannot be read");
  const std::uintmax_t have = size - static_cast<std::uintmax_t>(start);
  if (have != n)
    throw fail("is torn: its payload has " + std::to_string(have) + " bytes, its header says " + std::to_string(n));
  c.payload.resize(n);
  if (n && !in.read(c.payload.data(), static_cast<std::streamsize>(n))) throw fail("cannot be read to its end");
  if (coupling::hex64(coupling::fnv1a64(c.payload)) != sum)
    throw fail("is damaged: the checksum of its payload does not match its header (" + sum + ")");
  if (c.fingerprint != fingerprint)
    throw fail("holds a run of a different case (fingerprint " + c.fingerprint + ", " + c.progress + "; this case gives " +
               fingerprint + ")");
  return c;
}

}  // namespace drillsim::app
