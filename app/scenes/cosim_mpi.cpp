// Live cutters on other MPI ranks (cosim_mpi.hpp).
#include "cosim_mpi.hpp"

#include "coupling_mpi.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/dem/state_io.hpp"

#include <functional>
#include <sstream>
#include <stdexcept>

namespace drillsim::app {

namespace {
namespace cp = drillsim::coupling;
enum class Msg : std::uint8_t { Setup = 1, WarmUp, Advance, Save, Stop };

template <class IO, class C>
void io_command(IO& io, C& c) {
  dem::transfer(io, c.duration_s, c.speed_m_s, c.force_control, c.depth_end_m, c.target_fn_N_m);
}
template <class IO, class R>
void io_response(IO& io, R& r) {
  dem::transfer(io, r.steps, r.duration_s, r.ft_N_m, r.fn_N_m, r.ft_sd_N_m, r.fn_sd_N_m, r.travel_m, r.depth_start_m,
                r.depth_end_m, r.mean_depth_m);
}

class RemoteCutter : public cp::LiveCutter {
 public:
  RemoteCutter(int rank, std::size_t k) : rank_(rank), tag_(static_cast<int>(k)) {}
  ~RemoteCutter() override {
    try {
      send(Msg::Stop, "");
    } catch (...) {  // MPI is gone: nothing left to release
    }
  }
  void await_setup() {
    dem::StateReader r = reply(Msg::Setup);
    std::string err;
    r.get(err);
    if (!err.empty()) throw RunError("cosim: rank " + std::to_string(rank_) + " could not set up live cutter " +
                                     std::to_string(tag_ + 1) + ": " + err);
    r.get(dt_);
    r.get(describe_);
  }
  double time_step_s() const override { return dt_; }
  void warm_up(const cp::CutterCommand& c, double distance_m) override {
    std::ostringstream os;
    dem::StateWriter w(os);
    io_command(w, c);
    w.put(distance_m);
    send(Msg::WarmUp, os.str());
    ++acks_;
  }
  cp::CutterResponse advance(const cp::CutterCommand& c) override {
    post(c);
    return collect();
  }
  bool remote() const override { return true; }
  void post(const cp::CutterCommand& c) override {
    std::ostringstream os;
    dem::StateWriter w(os);
    io_command(w, c);
    send(Msg::Advance, os.str());
  }
  cp::CutterResponse collect() override {
    std::string err;
    while (acks_ > 0) {
      dem::StateReader r = reply(Msg::WarmUp);
      r.get(err);
      --acks_;
      if (!err.empty()) {
        (void)reply(Msg::Advance);  // the interval, which the rank answered with the same failure
        throw std::runtime_error("while warming up: " + err);
      }
    }
    dem::StateReader r = reply(Msg::Advance);
    r.get(err);
    if (!err.empty()) throw std::runtime_error(err);
    cp::CutterResponse q;
    io_response(r, q);
    r.get(work_);
    return q;
  }
  std::string describe() const override { return describe_; }
  double work() const override { return work_; }
  void save_state(std::ostream& os) const override {
    send(Msg::Save, "");
    dem::StateReader r = reply(Msg::Save);
    std::string err, blob;
    r.get(err);
    if (!err.empty()) throw dem::StateError("rank " + std::to_string(rank_) + ": " + err);
    r.get(blob);
    os.write(blob.data(), static_cast<std::streamsize>(blob.size()));
  }
  void load_state(std::istream&) override {
    throw std::logic_error("RemoteCutter::load_state: a remote cutter is restored on its own rank");
  }

 private:
  void send(Msg m, const std::string& body) const {
    std::string s(1, static_cast<char>(m));
    s += body;
    mpi::send(s, rank_, tag_);
  }
  // The next reply of this cutter; it must be of kind m.
  dem::StateReader reply(Msg m) const {
    mpi::recv(buf_, rank_, tag_);
    if (buf_.empty() || static_cast<Msg>(buf_[0]) != m)
      throw std::runtime_error("cosim: rank " + std::to_string(rank_) + " answered out of turn");
    in_.str(buf_.substr(1));
    in_.clear();
    return dem::StateReader(in_);
  }
  int rank_, tag_;
  double dt_ = 0, work_ = 0;
  std::string describe_;
  int acks_ = 0;
  mutable std::string buf_;
  mutable std::istringstream in_;
};

std::string reply_text(Msg m, const std::function<void(dem::StateWriter&)>& body) {
  std::ostringstream os;
  os.put(static_cast<char>(m));
  dem::StateWriter w(os);
  body(w);
  return os.str();
}
}  // namespace

int cosim_rank_of(std::size_t k, int ranks) { return ranks > 1 ? static_cast<int>(k % static_cast<std::size_t>(ranks)) : 0; }

std::unique_ptr<cp::LiveCutter> remote_cutter(int rank, std::size_t k) { return std::make_unique<RemoteCutter>(rank, k); }

void await_remote_setup(cp::LiveCutter& c) { static_cast<RemoteCutter&>(c).await_setup(); }

std::string serve_cutters(std::vector<std::pair<std::size_t, std::unique_ptr<cp::LiveCutter>>>& mine,
                          const std::string& setup_error) {
  std::string first;
  auto find = [&](int tag) -> cp::LiveCutter* {
    for (auto& [k, c] : mine)
      if (static_cast<int>(k) == tag) return c.get();
    return nullptr;
  };
  for (auto& [k, c] : mine) {
    mpi::send(reply_text(Msg::Setup, [&](dem::StateWriter& w) {
                w.put(setup_error);
                w.put(c ? c->time_step_s() : 0.0);
                w.put(c ? c->describe() : std::string());
              }),
              0, static_cast<int>(k));
  }
  std::size_t open = mine.size();
  std::string failed;  // a cutter that failed answers every later request with its failure
  std::string msg;
  while (open > 0) {
    const int tag = mpi::recv(msg, 0, mpi::kAnyTag);
    cp::LiveCutter* c = find(tag);
    if (msg.empty()) continue;
    const Msg m = static_cast<Msg>(msg[0]);
    std::istringstream is(msg.substr(1));
    dem::StateReader r(is);
    const std::string err0 = !setup_error.empty() ? setup_error : (c ? failed : std::string("no such cutter on this rank"));
    std::string out;
    switch (m) {
      case Msg::Stop:
        --open;
        continue;
      case Msg::WarmUp: {
        cp::CutterCommand cmd;
        io_command(r, cmd);
        const double d = r.get<double>();
        std::string err = err0;
        if (err.empty()) try {
            c->warm_up(cmd, d);
          } catch (const std::exception& e) {
            err = failed = e.what();
          }
        out = reply_text(m, [&](dem::StateWriter& w) { w.put(err); });
        break;
      }
      case Msg::Advance: {
        cp::CutterCommand cmd;
        io_command(r, cmd);
        std::string err = err0;
        cp::CutterResponse q;
        if (err.empty()) try {
            q = c->advance(cmd);
          } catch (const std::exception& e) {
            err = failed = e.what();
          }
        out = reply_text(m, [&](dem::StateWriter& w) {
          w.put(err);
          io_response(w, q);
          w.put(c ? c->work() : 0.0);
        });
        break;
      }
      case Msg::Save: {
        std::string err = err0, blob;
        if (err.empty()) try {
            std::ostringstream os;
            c->save_state(os);
            blob = os.str();
          } catch (const std::exception& e) {
            err = e.what();
          }
        out = reply_text(m, [&](dem::StateWriter& w) {
          w.put(err);
          w.put(blob);
        });
        break;
      }
      default:
        out = reply_text(m, [&](dem::StateWriter& w) { w.put(std::string("unknown request")); });
    }
    if (first.empty() && !failed.empty()) first = failed;
    mpi::send(out, 0, tag);
  }
  return first;
}

}  // namespace drillsim::app
