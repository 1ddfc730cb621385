// SUNDIALS CVODE 6.4 backend of drillsim::ds::Integrator.
//
// Ownership: every SUNDIALS object is held by a unique_ptr with a custom deleter. Members are
// declared so that destruction runs CVODE memory -> nonlinear solver -> linear solver -> matrix
// -> vectors -> SUNContext (the reverse of what depends on what).
//
// Vectors use the serial N_Vector's fused operations (N_VEnableFusedOps_Serial): CVODE's
// multi-vector updates in one pass, bit-identical results and less time (docs/PERFORMANCE.md).
//
// C callbacks (rhs, Jacobian, roots, error handler) never let a C++ exception cross the C frames
// of CVODE: an exception is stored, the callback returns -1 (unrecoverable), and it is rethrown
// once CVode() has returned.
#include "integrator_internal.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_linearsolver.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace drillsim::ds::detail {
namespace {

static_assert(std::is_same_v<sunrealtype, double>, "drillsim expects SUNDIALS built with double precision");

// ---------------------------------------------------------------- RAII for SUNDIALS objects
struct ContextDeleter {
  void operator()(SUNContext c) const noexcept { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const noexcept { SUNMatDestroy(m); }
};
struct LinSolDeleter {
  void operator()(SUNLinearSolver s) const noexcept { SUNLinSolFree(s); }
};
struct NonlinSolDeleter {
  void operator()(SUNNonlinearSolver s) const noexcept { SUNNonlinSolFree(s); }
};
struct CvodeMemDeleter {
  void operator()(void* mem) const noexcept { CVodeFree(&mem); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinSolDeleter>;
using NonlinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinSolDeleter>;
using CvodeMemPtr = std::unique_ptr<void, CvodeMemDeleter>;

template <class P>
P created(P p, const char* what) {
  if (!p) throw std::runtime_error(std::string("CVODE integrator: could not create ") + what);
  return p;
}

/// CVodeGetReturnFlagName returns malloc'ed memory owned by the caller.
std::string flag_name(int flag) {
  char* raw = CVodeGetReturnFlagName(flag);
  std::string name = raw ? raw : ("flag " + std::to_string(flag));
  std::free(raw);
  return name;
}

const char* hint_for(int flag) {
  switch (flag) {
    case CV_TOO_MUCH_WORK:
      return "too many steps: raise solver.max_steps or loosen tolerances";
    case CV_TOO_MUCH_ACC:
      return "requested accuracy is beyond machine precision: loosen rtol/atol";
    case CV_ERR_FAILURE:
      return "error test failed repeatedly or with |h| = hmin: the solution may be singular "
             "(blowing up), the right-hand side discontinuous (use events + reset()), or the "
             "tolerances too tight";
    case CV_CONV_FAILURE:
      return "the nonlinear solver failed to converge repeatedly: the solution may be "
             "singular (blowing up); for stiff problems use BDF rather than Adams, check the "
             "analytic Jacobian and bandwidth, or limit max_step";
    case CV_LINIT_FAIL:
    case CV_LSETUP_FAIL:
    case CV_LSOLVE_FAIL:
      return "the linear solver failed: the iteration matrix may be singular or the Jacobian "
             "inconsistent with the declared bandwidth";
    case CV_RHSFUNC_FAIL:
      return "the right-hand side failed unrecoverably";
    case CV_FIRST_RHSFUNC_ERR:
      return "the right-hand side returned non-finite values at the initial state";
    case CV_REPTD_RHSFUNC_ERR:
    case CV_UNREC_RHSFUNC_ERR:
      return "the right-hand side kept returning non-finite values: the solution may be "
             "blowing up";
    case CV_RTFUNC_FAIL:
      return "an event (root) function failed";
    case CV_TOO_CLOSE:
      return "t_out is too close to the start time";
    case CV_ILL_INPUT:
      return "illegal input: check the solver options and the initial state";
    default:
      return "";
  }
}

// ---------------------------------------------------------------- Schur band Newton solver
// A SUNLinearSolver for the band Newton matrix A = I − γJ of a system whose state is pairs
// (q_k, v_k) with q_k' = v_k (OdeSystem::velocity_pairs). Rows 2k of A are then Δq_k − γΔv_k,
// so Δq = r_q + γΔv and the velocity rows become
//   S Δv = r_v − A_vq r_q,   S = A_vv + γ A_vq   (m = n/2 unknowns),
// with A_vq, A_vv the velocity rows' entries in the position and velocity columns. S is banded
// with ml_s = ⌈(ml − 1)/2⌉, mu_s = ⌊(mu + 1)/2⌋ and factored by SUNDIALS' band LU (partial
// pivoting): about a quarter of the work of the full band LU, the same solution to rounding.
// When a row 2k is not exactly (1, −γ) (a difference-quotient Jacobian, a system that declares
// pairs wrongly) the setup falls back to the full band LU.
class SchurBandSolver {
 public:
  SchurBandSolver(N_Vector y, SUNMatrix A, SUNContext ctx)
      : n_(SUNBandMatrix_Rows(A)), m_(n_ / 2), mu_(SUNBandMatrix_UpperBandwidth(A)),
        ml_(SUNBandMatrix_LowerBandwidth(A)) {
    const sunindextype mus = std::min<sunindextype>((mu_ + 1) / 2, std::max<sunindextype>(m_ - 1, 0));
    const sunindextype mls = std::min<sunindextype>(ml_ / 2, std::max<sunindextype>(m_ - 1, 0));
    rv_.reset(created(N_VNew_Serial(m_, ctx), "N_Vector"));
    dv_.reset(created(N_VNew_Serial(m_, ctx), "N_Vector"));
    S_.reset(created(SUNBandMatrix(m_, mus, mls, ctx), "band SUNMatrix"));
    ls_S_.reset(created(SUNLinSol_Band(rv_.get(), S_.get(), ctx), "band linear solver"));
    full_.reset(created(SUNLinSol_Band(y, A, ctx), "band linear solver"));
  }
  int initialize() {
    const int a = SUNLinSolInitialize(ls_S_.get());
    return a != 0 ? a : SUNLinSolInitialize(full_.get());
  }
  int setup(SUNMatrix A) {
    reduced_ = n_ % 2 == 0 && m_ > 0 && pairs_intact(A);
    if (!reduced_) {
      ++fallbacks_;
      return last_flag_ = SUNLinSolSetup(full_.get(), A);
    }
    SUNMatZero(S_.get());
    for (sunindextype k = 0; k < m_; ++k) {
      const sunindextype r = 2 * k + 1;
      for (sunindextype c = std::max<sunindextype>(0, r - ml_); c <= std::min(n_ - 1, r + mu_); ++c) {
        const double a = SM_ELEMENT_B(A, r, c);
        if (a != 0.0) SM_ELEMENT_B(S_.get(), k, c / 2) += c % 2 == 0 ? gamma_ * a : a;
      }
    }
    return last_flag_ = SUNLinSolSetup(ls_S_.get(), S_.get());
  }
  int solve(SUNMatrix A, N_Vector x, N_Vector b, double tol) {
    if (!reduced_) return last_flag_ = SUNLinSolSolve(full_.get(), A, x, b, tol);
    const double* bb = N_VGetArrayPointer(b);
    double* rv = N_VGetArrayPointer(rv_.get());
    for (sunindextype k = 0; k < m_; ++k) {
      const sunindextype r = 2 * k + 1;
      double v = bb[r];
      // Position columns (even) of the velocity row: first even column at or after r − ml.
      sunindextype c = std::max<sunindextype>(0, r - ml_);
      if (c % 2 != 0) ++c;
      for (; c <= std::min(n_ - 1, r + mu_); c += 2) v -= SM_ELEMENT_B(A, r, c) * bb[c];
      rv[k] = v;
    }
    if ((last_flag_ = SUNLinSolSolve(ls_S_.get(), S_.get(), dv_.get(), rv_.get(), tol)) != 0) return last_flag_;
    const double* dv = N_VGetArrayPointer(dv_.get());
    double* xx = N_VGetArrayPointer(x);
    for (sunindextype k = 0; k < m_; ++k) {
      xx[2 * k] = bb[2 * k] + gamma_ * dv[k];  // bb read before xx is written (x may alias b)
      xx[2 * k + 1] = dv[k];
    }
    return last_flag_ = 0;
  }
  sunindextype last_flag() const { return last_flag_; }
  long fallbacks() const { return fallbacks_; }

 private:
  /// Rows 2k of A are exactly e_{2k} − γ e_{2k+1} with one γ; sets gamma_.
  bool pairs_intact(SUNMatrix A) {
    gamma_ = -SM_ELEMENT_B(A, 0, 1);
    for (sunindextype k = 0; k < m_; ++k) {
      const sunindextype r = 2 * k;
      for (sunindextype c = std::max<sunindextype>(0, r - ml_); c <= std::min(n_ - 1, r + mu_); ++c) {
        const double want = c == r ? 1.0 : c == r + 1 ? -gamma_ : 0.0;
        if (SM_ELEMENT_B(A, r, c) != want) return false;
      }
    }
    return true;
  }

  const sunindextype n_, m_, mu_, ml_;
  VectorPtr rv_, dv_;
  MatrixPtr S_;
  LinSolPtr ls_S_, full_;
  double gamma_ = 0.0;
  bool reduced_ = false;
  int last_flag_ = 0;
  long fallbacks_ = 0;
};

SchurBandSolver* schur_of(SUNLinearSolver S) { return static_cast<SchurBandSolver*>(S->content); }

/// Wrap a SchurBandSolver as a SUNLinearSolver (direct, custom); SUNLinSolFree deletes it.
SUNLinearSolver make_schur_linear_solver(N_Vector y, SUNMatrix A, SUNContext ctx) {
  auto impl = std::make_unique<SchurBandSolver>(y, A, ctx);
  SUNLinearSolver S = created(SUNLinSolNewEmpty(ctx), "linear solver");
  S->content = impl.release();
  S->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; };
  S->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
  S->ops->initialize = [](SUNLinearSolver s) { return schur_of(s)->initialize(); };
  S->ops->setup = [](SUNLinearSolver s, SUNMatrix a) { return schur_of(s)->setup(a); };
  S->ops->solve = [](SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, sunrealtype tol) {
    return schur_of(s)->solve(a, x, b, tol);
  };
  S->ops->lastflag = [](SUNLinearSolver s) { return schur_of(s)->last_flag(); };
  S->ops->free = [](SUNLinearSolver s) {
    if (s == nullptr) return 0;
    delete schur_of(s);
    s->content = nullptr;
    SUNLinSolFreeEmpty(s);
    return 0;
  };
  return S;
}

// ---------------------------------------------------------------- the integrator
class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                  const Eigen::VectorXd& y0);
  CvodeIntegrator(const CvodeIntegrator&) = delete;  // CVODE holds `this` as user data
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  void reset(double t0, const Eigen::VectorXd& y0) override;
  AdvanceResult advance(double t_out, Eigen::VectorXd& y) override;
  double time() const override { return t_; }
  IntegratorStats stats() const override;

 private:
  static int rhs_cb(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data);
  static int jac_cb(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void* user_data,
                    N_Vector tmp1, N_Vector tmp2, N_Vector tmp3);
  static int root_cb(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data);
  static void err_cb(int error_code, const char* module, const char* function, char* msg,
                     void* eh_data);

  void check(int flag, const char* call) const;
  IntegratorStats raw_counters() const;
  void copy_in(const Eigen::VectorXd& y0);
  void init_roots();

  const OdeSystem& sys_;
  const sunindextype n_;
  const Method method_;
  int n_events_ = 0;
  int mu_ = -1, ml_ = -1;  ///< band half-bandwidths when the band solver is used
  bool band_ = false;
  bool analytic_jac_ = false;
  std::string method_text_;

  // Declaration order = reverse destruction order (see file comment).
  ContextPtr ctx_;
  VectorPtr y_;
  MatrixPtr A_;
  LinSolPtr ls_;
  NonlinSolPtr nls_;
  CvodeMemPtr mem_;

  Eigen::MatrixXd jac_scratch_;  ///< dense Jacobian handed to OdeSystem::jacobian
  bool sparse_jac_ = false;      ///< band solver fed by OdeSystem::sparse_jacobian (no n×n matrix)
  std::vector<Eigen::Triplet<double>> jac_entries_;
  std::vector<int> root_info_;
  double t_ = 0.0;

  std::exception_ptr pending_;  ///< exception caught inside a C callback
  std::string last_error_;      ///< last CVODE error message (error handler)
  std::string last_warning_;
  long warnings_ = 0;
  bool stalled_ = false;        ///< CVODE warned "t + h = t": time no longer advances
  double stalled_t_ = 0.0;

  IntegratorStats accum_;  ///< counters accumulated before the last CVodeReInit
  bool fresh_ = true;      ///< no CVode() call since construction / last ReInit
  long roots_found_ = 0;
  long resets_ = 0;
};

CvodeIntegrator::CvodeIntegrator(const OdeSystem& sys, const IntegratorOptions& opt, double t0,
                                 const Eigen::VectorXd& y0)
    : sys_(sys), n_(sys.size()), method_(opt.method), n_events_(sys.num_events()), t_(t0) {
  SUNContext raw_ctx = nullptr;
  if (SUNContext_Create(nullptr, &raw_ctx) != 0 || raw_ctx == nullptr) {
    throw std::runtime_error("CVODE integrator: could not create SUNContext");
  }
  ctx_.reset(raw_ctx);

  y_.reset(created(N_VNew_Serial(n_, ctx_.get()), "N_Vector"));
  check(N_VEnableFusedOps_Serial(y_.get(), SUNTRUE), "N_VEnableFusedOps_Serial");  // CVODE's clones inherit it
  copy_in(y0);

  mem_.reset(created(CVodeCreate(method_ == Method::BDF ? CV_BDF : CV_ADAMS, ctx_.get()),
                     "CVODE memory"));
  // Route CVODE's diagnostics into this object instead of stderr.
  check(CVodeSetErrHandlerFn(mem_.get(), &CvodeIntegrator::err_cb, this), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem_.get(), &CvodeIntegrator::rhs_cb, t0, y_.get()), "CVodeInit");
  check(CVodeSetUserData(mem_.get(), this), "CVodeSetUserData");

  if (opt.atol.size() == 1) {
    check(CVodeSStolerances(mem_.get(), opt.rtol, opt.atol.front()), "CVodeSStolerances");
  } else if (opt.atol.size() == static_cast<std::size_t>(n_)) {
    VectorPtr atol(created(N_VNew_Serial(n_, ctx_.get()), "N_Vector"));
    std::copy(opt.atol.begin(), opt.atol.end(), N_VGetArrayPointer(atol.get()));
    check(CVodeSVtolerances(mem_.get(), opt.rtol, atol.get()), "CVodeSVtolerances");  // copies
  } else {
    throw std::invalid_argument("CVODE integrator: atol must have size 1 or " + std::to_string(n_));
  }

  if (method_ == Method::BDF) {
    const auto [mu, ml] = effective_bandwidth(sys);
    const bool has_band = mu >= 0 && ml >= 0;
    const bool pairs = has_band && sys.velocity_pairs() && n_ % 2 == 0;
    const bool schur = opt.linear_solver == LinearSolver::Schur ||
                       (opt.linear_solver == LinearSolver::Auto && pairs);
    band_ = schur || opt.linear_solver == LinearSolver::Band ||
            (opt.linear_solver == LinearSolver::Auto && has_band);
    if (band_ && !has_band) {
      throw std::invalid_argument("CVODE integrator: band solver requested without bandwidth");
    }
    if (schur && !pairs) {
      throw std::invalid_argument("CVODE integrator: Schur solver requested without velocity pairs");
    }
    if (band_) {
      mu_ = mu;
      ml_ = ml;
      A_.reset(created(SUNBandMatrix(n_, mu_, ml_, ctx_.get()), "band SUNMatrix"));
      const std::string bw = "mu=" + std::to_string(mu_) + ", ml=" + std::to_string(ml_);
      if (schur) {
        ls_.reset(make_schur_linear_solver(y_.get(), A_.get(), ctx_.get()));
        method_text_ = "CVODE BDF, band Newton on the velocities (Schur, " + bw + ")";
      } else {
        ls_.reset(created(SUNLinSol_Band(y_.get(), A_.get(), ctx_.get()), "band linear solver"));
        method_text_ = "CVODE BDF, band Newton (" + bw + ")";
      }
    } else {
      A_.reset(created(SUNDenseMatrix(n_, n_, ctx_.get()), "dense SUNMatrix"));
      ls_.reset(created(SUNLinSol_Dense(y_.get(), A_.get(), ctx_.get()), "dense linear solver"));
      method_text_ = "CVODE BDF, dense Newton";
    }
    // Newton is CVODE's default nonlinear solver once a linear solver is attached.
    check(CVodeSetLinearSolver(mem_.get(), ls_.get(), A_.get()), "CVodeSetLinearSolver");

    // Probe once whether the system provides an analytic Jacobian: entries (band solver, large
    // systems: no n×n scratch) or a dense matrix.
    sparse_jac_ = band_ && sys_.sparse_jacobian(t0, y0.data(), jac_entries_);
    if (sparse_jac_) {
      analytic_jac_ = true;
      check(CVodeSetJacFn(mem_.get(), &CvodeIntegrator::jac_cb), "CVodeSetJacFn");
    } else if (jac_scratch_ = Eigen::MatrixXd::Zero(n_, n_);
               (analytic_jac_ = sys_.jacobian(t0, y0.data(), jac_scratch_))) {
      if (jac_scratch_.rows() != n_ || jac_scratch_.cols() != n_) {
        throw std::invalid_argument("OdeSystem::jacobian must not resize J");
      }
      check(CVodeSetJacFn(mem_.get(), &CvodeIntegrator::jac_cb), "CVodeSetJacFn");
    } else {
      jac_scratch_.resize(0, 0);  // CVODE uses its difference-quotient Jacobian
    }
  } else {
    nls_.reset(created(SUNNonlinSol_FixedPoint(y_.get(), 0, ctx_.get()),
                       "fixed-point nonlinear solver"));
    check(CVodeSetNonlinearSolver(mem_.get(), nls_.get()), "CVodeSetNonlinearSolver");
    method_text_ = "CVODE Adams, fixed point";
  }

  check(CVodeSetMaxNumSteps(mem_.get(), opt.max_steps), "CVodeSetMaxNumSteps");
  if (opt.max_step > 0.0) check(CVodeSetMaxStep(mem_.get(), opt.max_step), "CVodeSetMaxStep");
  if (opt.initial_step > 0.0) {
    check(CVodeSetInitStep(mem_.get(), opt.initial_step), "CVodeSetInitStep");
  }
  if (opt.max_order > 0) check(CVodeSetMaxOrd(mem_.get(), opt.max_order), "CVodeSetMaxOrd");
  if (method_ == Method::BDF && opt.stability_limit_detection)
    check(CVodeSetStabLimDet(mem_.get(), SUNTRUE), "CVodeSetStabLimDet");

  init_roots();
  accum_.method = method_text_;
}

void CvodeIntegrator::init_roots() {
  n_events_ = sys_.num_events();
  if (n_events_ < 0) throw std::invalid_argument("OdeSystem::num_events() must be >= 0");
  // nrtfn = 0 frees CVODE's root memory, so this also handles a system that drops its events.
  check(CVodeRootInit(mem_.get(), n_events_, n_events_ > 0 ? &CvodeIntegrator::root_cb : nullptr),
        "CVodeRootInit");
  root_info_.assign(static_cast<std::size_t>(n_events_), 0);
}

void CvodeIntegrator::copy_in(const Eigen::VectorXd& y0) {
  if (y0.size() != n_) {
    throw std::invalid_argument("CVODE integrator: state has size " + std::to_string(y0.size()) +
                                ", expected " + std::to_string(n_));
  }
  std::copy(y0.data(), y0.data() + n_, N_VGetArrayPointer(y_.get()));
}

void CvodeIntegrator::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::string msg = std::string("CVODE integrator: ") + call + " failed with " + flag_name(flag);
  if (!last_error_.empty()) msg += ": " + last_error_;
  if (flag == CV_ILL_INPUT) throw std::invalid_argument(msg);
  throw std::runtime_error(msg);
}

void CvodeIntegrator::reset(double t0, const Eigen::VectorXd& y0) {
  if (!std::isfinite(t0) || !y0.allFinite()) {
    throw std::invalid_argument("CVODE integrator: reset() with non-finite time or state");
  }
  copy_in(y0);
  // CVodeReInit zeroes CVODE's counters (the linear solver ones at the next CVode call):
  // fold them into the running totals first.
  accum_ = stats();
  fresh_ = true;
  last_error_.clear();
  check(CVodeReInit(mem_.get(), t0, y_.get()), "CVodeReInit");
  if (sys_.num_events() != n_events_) init_roots();  // otherwise ReInit restarts root finding
  t_ = t0;
  ++resets_;
}

AdvanceResult CvodeIntegrator::advance(double t_out, Eigen::VectorXd& y) {
  if (!std::isfinite(t_out) || t_out < t_) {
    std::ostringstream os;
    os.precision(17);
    os << "CVODE integrator: advance(t_out = " << t_out << ") must not go back from t = " << t_;
    throw std::invalid_argument(os.str());
  }
  AdvanceResult res;
  res.root_dir.assign(static_cast<std::size_t>(n_events_), 0);
  res.t = t_;
  y.resize(n_);
  if (t_out == t_) {  // nothing to do (CVode would report CV_TOO_CLOSE)
    std::copy_n(N_VGetArrayPointer(y_.get()), n_, y.data());
    return res;
  }

  long nst0 = 0;
  if (!fresh_) CVodeGetNumSteps(mem_.get(), &nst0);
  pending_ = nullptr;
  last_error_.clear();
  last_warning_.clear();
  stalled_ = false;
  sunrealtype tret = t_;
  const int flag = CVode(mem_.get(), t_out, y_.get(), &tret, CV_NORMAL);
  fresh_ = false;
  t_ = tret;  // on failure CVODE returns the time reached and y(tret)
  std::copy_n(N_VGetArrayPointer(y_.get()), n_, y.data());

  if (pending_) {  // exception from a callback: rethrow the original
    std::exception_ptr e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  if (flag < 0 || stalled_) {
    long nst = 0;
    CVodeGetNumSteps(mem_.get(), &nst);
    std::ostringstream os;
    os.precision(10);
    os << method_text_ << ": CVode failed with " << (stalled_ ? "step size underflow" : flag_name(flag))
       << " at t = " << tret << " s after " << (nst - nst0) << " steps in this advance ("
       << (accum_.steps + nst) << " in total)";
    if (stalled_) {
      std::string w = last_warning_;
      if (const auto pos = w.find(" The solver will continue anyway"); pos != std::string::npos) {
        w.erase(pos);
      }
      while (!w.empty() && w.back() == '.') w.pop_back();
      os << ": " << w
         << ". Hint: the step size fell below the time resolution (t + h == t at t = "
         << stalled_t_ << " s): the solution may be singular (blowing up), the right-hand "
         << "side discontinuous (use events + reset()), or the tolerances too tight";
    } else {
      if (!last_error_.empty()) os << ": " << last_error_;
      if (!last_warning_.empty()) os << " [last warning: " << last_warning_ << "]";
      const char* hint = hint_for(flag);
      if (*hint != '\0') os << ". Hint: " << hint;
    }
    throw IntegrationError(os.str(), tret);
  }

  res.t = tret;
  if (flag == CV_ROOT_RETURN) {
    check(CVodeGetRootInfo(mem_.get(), root_info_.data()), "CVodeGetRootInfo");
    res.root = true;
    res.root_dir = root_info_;
    ++roots_found_;
  }
  return res;
}

IntegratorStats CvodeIntegrator::raw_counters() const {
  IntegratorStats s;
  void* mem = mem_.get();
  CVodeGetNumSteps(mem, &s.steps);
  CVodeGetNumRhsEvals(mem, &s.rhs_evals);
  CVodeGetNumLinSolvSetups(mem, &s.linear_setups);
  CVodeGetNumNonlinSolvIters(mem, &s.nonlinear_iters);
  CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_conv_fails);
  CVodeGetNumErrTestFails(mem, &s.error_test_fails);
  if (n_events_ > 0) CVodeGetNumGEvals(mem, &s.root_evals);
  if (ls_) {
    long nfe_ls = 0;
    CVodeGetNumLinRhsEvals(mem, &nfe_ls);  // difference-quotient Jacobian evaluations
    s.rhs_evals += nfe_ls;
    CVodeGetNumJacEvals(mem, &s.jac_evals);
  }
  sunrealtype h = 0.0;
  CVodeGetLastStep(mem, &h);
  s.last_step = h;
  return s;
}

IntegratorStats CvodeIntegrator::stats() const {
  IntegratorStats s = accum_;
  s.method = method_text_;
  if (!fresh_) {
    const IntegratorStats r = raw_counters();
    accumulate(s, r);  // raw_counters() has no roots_found or resets: those are set below
    if (r.steps > 0) s.last_step = r.last_step;
  }
  s.roots_found = roots_found_;
  s.resets = resets_;
  return s;
}

// ---------------------------------------------------------------- C callbacks
int CvodeIntegrator::rhs_cb(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  if (self->stalled_) return -1;  // stop CVode: see err_cb
  sunrealtype* f = N_VGetArrayPointer(ydot);
  try {
    self->sys_.rhs(t, N_VGetArrayPointer(y), f);
  } catch (...) {
    self->pending_ = std::current_exception();
    return -1;  // unrecoverable: CVode returns CV_RHSFUNC_FAIL, we rethrow
  }
  for (sunindextype i = 0; i < self->n_; ++i) {
    if (!std::isfinite(f[i])) return 1;  // recoverable: CVODE retries with a smaller step
  }
  return 0;
}

int CvodeIntegrator::jac_cb(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J,
                            void* user_data, N_Vector /*tmp1*/, N_Vector /*tmp2*/,
                            N_Vector /*tmp3*/) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  Eigen::MatrixXd& Jd = self->jac_scratch_;
  const sunindextype n = self->n_;
  if (self->sparse_jac_) {
    try {
      if (!self->sys_.sparse_jacobian(t, N_VGetArrayPointer(y), self->jac_entries_))
        throw std::logic_error("OdeSystem::sparse_jacobian returned false after providing a Jacobian");
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
    SUNMatZero(J);
    const sunindextype mu = self->mu_, ml = self->ml_;
    for (const auto& e : self->jac_entries_) {
      const sunindextype i = e.row(), j = e.col();
      if (!std::isfinite(e.value())) return 1;  // recoverable
      if (i - j <= ml && j - i <= mu) SM_ELEMENT_B(J, i, j) += e.value();
    }
    return 0;
  }
  try {
    Jd.setZero();
    if (!self->sys_.jacobian(t, N_VGetArrayPointer(y), Jd)) {
      throw std::logic_error("OdeSystem::jacobian returned false after providing a Jacobian at "
                             "construction");
    }
    if (Jd.rows() != n || Jd.cols() != n) {
      throw std::logic_error("OdeSystem::jacobian must not resize J");
    }
  } catch (...) {
    self->pending_ = std::current_exception();
    return -1;
  }
  if (!Jd.allFinite()) return 1;  // recoverable

  if (self->band_) {
    const sunindextype mu = self->mu_, ml = self->ml_;
    for (sunindextype j = 0; j < n; ++j) {
      sunrealtype* col = SM_COLUMN_B(J, j);  // points at the diagonal entry (j, j)
      const sunindextype i0 = std::max<sunindextype>(0, j - mu);
      const sunindextype i1 = std::min<sunindextype>(n - 1, j + ml);
      for (sunindextype i = i0; i <= i1; ++i) col[i - j] = Jd(i, j);
    }
  } else {
    // Both SUNDIALS dense and Eigen default storage are column-major and contiguous.
    std::copy_n(Jd.data(), n * n, SM_DATA_D(J));
  }
  return 0;
}

int CvodeIntegrator::root_cb(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  try {
    self->sys_.events(t, N_VGetArrayPointer(y), gout);
  } catch (...) {
    self->pending_ = std::current_exception();
    return -1;
  }
  return 0;
}

void CvodeIntegrator::err_cb(int error_code, const char* module, const char* function, char* msg,
                             void* eh_data) {
  auto* self = static_cast<CvodeIntegrator*>(eh_data);
  try {
    std::string text = std::string(module ? module : "CVODE") + "/" + (function ? function : "?") +
                       ": " + (msg ? msg : "");
    while (!text.empty() && (text.back() == '.' || text.back() == '\n' || text.back() == ' ')) {
      text.pop_back();
    }
    if (error_code == CV_WARNING) {
      ++self->warnings_;
      // CVODE "continues anyway" after h fell below the resolution of t, typically forever
      // (up to max_steps): make the next rhs call fail so that CVode returns.
      if (!self->stalled_ && text.find("t + h = t") != std::string::npos) {
        self->stalled_ = true;
        sunrealtype tcur = 0.0;
        CVodeGetCurrentTime(self->mem_.get(), &tcur);
        self->stalled_t_ = tcur;
      }
      self->last_warning_ = std::move(text);
    } else {
      self->last_error_ = std::move(text);
    }
  } catch (...) {
    // Never throw through CVODE; losing a diagnostic message is acceptable.
  }
}

}  // namespace

std::unique_ptr<Integrator> make_cvode_integrator(const OdeSystem& sys, const IntegratorOptions& opt,
                                                  double t0, const Eigen::VectorXd& y0) {
  return std::make_unique<CvodeIntegrator>(sys, opt, t0, y0);
}

}  // namespace drillsim::ds::detail
