#pragma once
// Thread helpers: OpenMP when available, serial otherwise. Loops are static-scheduled and only
// write per-item results, so their outcome does not depend on the thread count.
#include <algorithm>
#include <cstddef>
#include <vector>

#ifdef DRILLSIM_DEM_OPENMP
#include <omp.h>
#define DEM_PRAGMA(x) _Pragma(#x)
#else
#define DEM_PRAGMA(x)
#endif

namespace drillsim::dem::detail {

/// Run f(chunk, begin, end) over [0, n) split into contiguous chunks 0..threads-1 (one per
/// thread; a single chunk 0 when run serially).
template <class F>
void parallel_chunks_indexed(int threads, std::size_t n, F&& f) {
#ifdef DRILLSIM_DEM_OPENMP
  if (threads > 1 && n >= 256) {
    const std::size_t t = static_cast<std::size_t>(threads);
    DEM_PRAGMA(omp parallel for schedule(static, 1) num_threads(threads))
    for (std::size_t k = 0; k < t; ++k) f(k, n * k / t, n * (k + 1) / t);
    return;
  }
#endif
  (void)threads;
  f(std::size_t{0}, std::size_t{0}, n);
}

/// Run f(begin, end) over [0, n) split into contiguous chunks, one per thread.
template <class F>
void parallel_chunks(int threads, std::size_t n, F&& f) {
  parallel_chunks_indexed(threads, n, [&](std::size_t, std::size_t b, std::size_t e) { f(b, e); });
}

/// Sum of v in a fixed association order (blocks of 1024, then the block sums), identical for
/// any thread count.
inline double ordered_sum(const std::vector<double>& v, int threads) {
  constexpr std::size_t B = 1024;
  const std::size_t nb = (v.size() + B - 1) / B;
  std::vector<double> part(nb, 0.0);
  parallel_chunks(threads, nb, [&](std::size_t b0, std::size_t b1) {
    for (std::size_t b = b0; b < b1; ++b) {
      double s = 0.0;
      const std::size_t e = std::min(v.size(), (b + 1) * B);
      for (std::size_t k = b * B; k < e; ++k) s += v[k];
      part[b] = s;
    }
  });
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

}  // namespace drillsim::dem::detail
