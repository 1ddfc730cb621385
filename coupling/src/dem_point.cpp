#include "drillsim/coupling/dem_point.hpp"

#include "drillsim/util/text.hpp"

#include <chrono>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

namespace drillsim::coupling {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

PointResult not_run(std::string note) {
  PointResult r;
  r.ft_N_m = r.fn_N_m = r.ft_se_N_m = r.fn_se_N_m = kNaN;
  r.note = std::move(note);
  return r;
}
}  // namespace

dem::CuttingParams dem_point_params(const dem::CuttingParams& base, const SweepPoint& pt) {
  dem::CuttingParams p = base;
  p.control = dem::AxialControl::ConstantDepth;
  p.speed = dem::CuttingSpeed::direct(pt.speed_m_s);
  p.depth_of_cut_m = pt.doc_m;
  p.allow_shallow_cut = true;  // the map spans shallow cuts; they carry a note
  if (pt.wear_m > 0) p.cutter = base.cutter.worn(pt.wear_m);
  if (pt.seed != 0) {
    p.sim.seed = pt.seed;
    p.conveyor.tile.seed = pt.seed;
  }
  return p;
}

PointResult run_dem_point(const dem::Specimen& rock, const dem::CuttingParams& base, const SweepPoint& pt) {
  const auto t0 = std::chrono::steady_clock::now();
  // CuttingSpeed::direct(0) would mean "from rpm".
  if (!(pt.speed_m_s > 0)) return not_run("not run: cutting speed must be > 0");
  PointResult res;
  try {
    dem::CuttingRun run(rock, dem_point_params(base, pt));
    run.run();
    const dem::CuttingSummary s = run.summary();
    res.ft_N_m = s.ft_N_m.mean;
    res.fn_N_m = s.fn_N_m.mean;
    res.ft_se_N_m = s.ft_N_m.se;
    res.fn_se_N_m = s.fn_N_m.se;
    res.ft_fn_corr = s.ft_fn_error_corr;
    res.work = static_cast<double>(s.cost.particle_steps);
    std::vector<std::string> w = s.warnings;
    if (!s.window.usable) w.push_back("steady window not usable: " + s.window.note);
    res.note = util::join(w, "; ");
  } catch (const dem::ParameterError& e) {
    res = not_run(std::string("refused: ") + e.what());
  } catch (const dem::DomainError& e) {
    res = not_run(std::string("failed: ") + e.what());
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

PointRunner dem_point_runner(dem::CuttingParams base, std::function<dem::Specimen()> make_specimen) {
  struct Shared {
    dem::CuttingParams base;
    std::function<dem::Specimen()> make;
    std::once_flag once;
    std::optional<dem::Specimen> rock;
  };
  auto sh = std::make_shared<Shared>();
  sh->base = std::move(base);
  sh->make = std::move(make_specimen);
  return [sh](const SweepPoint& pt) {
    std::call_once(sh->once, [&] { sh->rock.emplace(sh->make()); });
    return run_dem_point(*sh->rock, sh->base, pt);
  };
}

}  // namespace drillsim::coupling
