#pragma once
// A plain binary blob of a run's state for checkpoints (docs/COUPLING.md §10, "Checkpoint and
// resume"): numbers in the machine's byte order, vectors as a 64-bit count then their
// elements, every section opened by a tag that the reader checks. The library writes and reads
// the blob on a stream; storing it (a file, its checksum, atomic replacement) is the caller's.
// A blob is read back by the same build on the same kind of machine; anything that does not
// fit (a wrong tag, a count beyond the stream, a failed read) is a StateError.
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace drillsim::dem {

/// A saved state that cannot be read back, or that does not belong to the object reading it.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StateWriter {
 public:
  explicit StateWriter(std::ostream& os) : os_(os) {}
  template <class T>
    requires(std::is_arithmetic_v<T> || std::is_enum_v<T>)
  void put(T v) {
    os_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void put(bool v) { put<std::uint8_t>(v ? 1 : 0); }
  template <class T>
    requires(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
  void put(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    if (!v.empty()) os_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    os_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  void put(const std::vector<std::string>& v) {
    put<std::uint64_t>(v.size());
    for (const auto& s : v) put(s);
  }
  /// A section tag (checked by StateReader::tag).
  void tag(const char* name) { put(std::string(name)); }
  bool good() const { return static_cast<bool>(os_); }

 private:
  std::ostream& os_;
};

class StateReader {
 public:
  explicit StateReader(std::istream& is) : is_(is) {}
  template <class T>
    requires(std::is_arithmetic_v<T> || std::is_enum_v<T>)
  void get(T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      std::uint8_t b = 0;
      get(b);
      if (b > 1) throw StateError("saved state: a flag reads " + std::to_string(b));
      v = b != 0;
    } else {
      raw(&v, sizeof(T));
    }
  }
  template <class T>
  T get() {
    T v{};
    get(v);
    return v;
  }
  template <class T>
    requires(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
  void get(std::vector<T>& v) {
    const std::uint64_t n = count(sizeof(T));
    v.resize(static_cast<std::size_t>(n));
    if (n) raw(v.data(), static_cast<std::size_t>(n) * sizeof(T));
  }
  void get(std::string& s) {
    const std::uint64_t n = count(1);
    s.resize(static_cast<std::size_t>(n));
    if (n) raw(s.data(), static_cast<std::size_t>(n));
  }
  void get(std::vector<std::string>& v) {
    const std::uint64_t n = count(8);
    v.resize(static_cast<std::size_t>(n));
    for (auto& s : v) get(s);
  }
  /// A section tag: throws StateError unless the next one is `name`.
  void tag(const char* name) {
    std::string s;
    const std::uint64_t n = get<std::uint64_t>();
    if (n > 64) throw StateError(std::string("saved state: expected section '") + name + "', found garbage");
    s.resize(static_cast<std::size_t>(n));
    if (n) raw(s.data(), static_cast<std::size_t>(n));
    if (s != name) throw StateError(std::string("saved state: expected section '") + name + "', found '" + s + "'");
  }
  /// Throws StateError naming `what` unless saved == expected (a state of another set-up).
  template <class T>
  void expect(const char* what, T expected) {
    const T v = get<T>();
    if (!(v == expected))
      throw StateError(std::string("saved state does not fit: ") + what + " " + std::to_string(v) + ", this run has " +
                       std::to_string(expected));
  }
  /// Bytes left in the stream (when it can tell; otherwise a large number).
  std::uint64_t left() {
    const auto here = is_.tellg();
    if (here < 0) return ~std::uint64_t{0};
    is_.seekg(0, std::ios::end);
    const auto end = is_.tellg();
    is_.seekg(here);
    return end > here ? static_cast<std::uint64_t>(end - here) : 0;
  }

 private:
  void raw(void* p, std::size_t n) {
    is_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (static_cast<std::size_t>(is_.gcount()) != n) throw StateError("saved state ends early (truncated)");
  }
  std::uint64_t count(std::size_t elem) {
    const std::uint64_t n = get<std::uint64_t>();
    if (n > left() / elem) throw StateError("saved state: a count of " + std::to_string(n) + " runs past its end");
    return n;
  }
  std::istream& is_;
};

/// One member list for saving and loading: io is a StateWriter (the members may be const) or a
/// StateReader, each member is put or got in the order given.
template <class IO, class... T>
void transfer(IO& io, T&... x) {
  auto one = [&io](auto& v) {
    if constexpr (std::is_same_v<IO, StateWriter>) io.put(v);
    else io.get(v);
  };
  (one(x), ...);
}

}  // namespace drillsim::dem
