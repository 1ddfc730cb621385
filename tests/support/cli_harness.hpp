#pragma once
// Running the drillsim executable from tests: a self-removing temporary directory, file
// reading, shell quoting, and exe()/shell() capturing exit code, stdout and stderr.
// Needs DRILLSIM_EXE (set per test target in tests/CMakeLists.txt).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace drillsim::test {

namespace fs = std::filesystem;

/// A fresh directory under the system temp dir, removed with everything in it on destruction.
struct TempDir {
  fs::path path;
  TempDir() {
    static int n = 0;
    path = fs::temp_directory_path() /
           ("drillsim_test_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  /// Write text to path/name; returns the full path.
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Single-quote for /bin/sh.
inline std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Result {
  int code = -1;
  std::string out, err;
};

/// Run a shell command line; capture its exit code, stdout and stderr.
inline Result shell(const std::string& cmd_line) {
  TempDir tmp;
  const std::string cmd = cmd_line + " >" + quoted(tmp / "out") + " 2>" + quoted(tmp / "err");
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(tmp.path / "out");
  r.err = slurp(tmp.path / "err");
  return r;
}

/// Run the drillsim executable with args (each shell-quoted). env: a "NAME=value " prefix for
/// the child's environment (may be empty).
inline Result exe(const std::vector<std::string>& args, const std::string& env = {}) {
  std::string cmd = env + quoted(DRILLSIM_EXE);
  for (const std::string& a : args) {
    cmd += ' ';  // (not += " " + ...: GCC 12 -Wrestrict false positive, PR 105329)
    cmd += quoted(a);
  }
  return shell(cmd);
}

}  // namespace drillsim::test
