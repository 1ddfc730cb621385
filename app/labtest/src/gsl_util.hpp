#pragma once
// GSL set-up shared by the lab-test sources (private header).
#include <gsl/gsl_errno.h>

namespace drillsim::labtest {

/// GSL's default error handler aborts the process; every GSL call here checks its return code
/// instead. Called before the first GSL use (idempotent, thread-safe).
inline void gsl_init() {
  static const bool done = [] {
    gsl_set_error_handler_off();
    return true;
  }();
  (void)done;
}

}  // namespace drillsim::labtest
