// A root finder that behaves as MATLAB's fzero(f, x0) with default options, which Appendix C
// calls: an expanding bracket search from x0, abandoned on a non-finite or complex value, then Brent.
#pragma once
#include <cmath>
#include <limits>

namespace hhv::model {

/// One function value as MATLAB would see it: its real part and whether it is real.
template <typename Real>
struct FzeroSample {
  Real value;
  bool is_real;
};

/// Outcome of fzero. `root` is NaN when MATLAB's fzero would abort (exitflag −3) or fail.
template <typename Real>
struct FzeroResult {
  Real root;
  int evaluations;  ///< function evaluations spent
  bool found;       ///< false: aborted (non-finite / complex value) or the bracket search failed
};

/// fzero(f, x0) with TolX = eps: bracket search with dx = x0/50 (1/50 at 0) growing by √2,
/// probing x0 − dx then x0 + dx, then Brent's method (bisection, secant and inverse quadratic
/// interpolation) as in MATLAB's fzero.m. `f(x)` returns FzeroSample<Real>.
/// Costs at most `max_evaluations` calls of f (bounded loops); returns NaN past that.
template <typename Real, typename F>
FzeroResult<Real> fzero(F&& f, Real x0, int max_evaluations = 4000) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real tol = std::numeric_limits<Real>::epsilon();
  int n = 0;
  auto eval = [&](Real x, bool& ok) {
    const FzeroSample<Real> s = f(x);
    ++n;
    ok = s.is_real && std::isfinite(s.value);
    return s.value;
  };
  bool ok = true;
  Real fx = eval(x0, ok);
  if (!ok) return {nan, n, false};  // MATLAB errors out: value at the initial guess not finite
  if (fx == Real(0)) return {x0, n, true};

  // --- Bracket search -------------------------------------------------------------------------
  Real dx = (x0 != Real(0)) ? x0 / Real(50) : Real(1) / Real(50);
  const Real twosqrt = std::sqrt(Real(2));
  Real a = x0, fa = fx, b = x0, fb = fx;
  while ((fa > Real(0)) == (fb > Real(0))) {
    if (n >= max_evaluations) return {nan, n, false};
    dx = twosqrt * dx;
    a = x0 - dx;
    fa = eval(a, ok);
    if (!ok || !std::isfinite(a)) return {nan, n, false};  // exitflag −3
    if ((fa > Real(0)) != (fb > Real(0))) break;
    b = x0 + dx;
    fb = eval(b, ok);
    if (!ok || !std::isfinite(b)) return {nan, n, false};  // exitflag −3
  }

  // --- Brent's method, as fzero.m's main loop ---------------------------------------------------
  // Before the loop fc = fb, so the first pass sets c = a (the opposite side of the zero).
  Real c = b, fc = fb, d = b - a, e = d;
  while (fb != Real(0) && a != b) {
    // b is the best result so far, a the previous b, c on the opposite side of the zero.
    if ((fb > Real(0)) == (fc > Real(0))) {
      c = a;
      fc = fa;
      d = b - a;
      e = d;
    }
    if (std::fabs(fc) < std::fabs(fb)) {
      a = b; b = c; c = a;
      fa = fb; fb = fc; fc = fa;
    }
    const Real m = Real(0.5) * (c - b);
    const Real toler = Real(2) * tol * std::fmax(std::fabs(b), Real(1));
    if (std::fabs(m) <= toler || fb == Real(0)) break;
    if (n >= max_evaluations) return {nan, n, false};
    if (std::fabs(e) < toler || std::fabs(fa) <= std::fabs(fb)) {
      d = m;  // bisection
      e = m;
    } else {
      Real s = fb / fa, p, q;
      if (a == c) {  // linear interpolation
        p = Real(2) * m * s;
        q = Real(1) - s;
      } else {  // inverse quadratic interpolation
        q = fa / fc;
        const Real r = fb / fc;
        p = s * (Real(2) * m * q * (q - r) - (b - a) * (r - Real(1)));
        q = (q - Real(1)) * (r - Real(1)) * (s - Real(1));
      }
      if (p > Real(0)) q = -q; else p = -p;
      if (Real(2) * p < Real(3) * m * q - std::fabs(toler * q) && p < std::fabs(Real(0.5) * e * q)) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    }
    a = b;
    fa = fb;
    if (std::fabs(d) > toler) b = b + d;
    else if (b > c) b = b - toler;
    else b = b + toler;
    fb = f(b).value;  // fzero.m does not re-check finiteness inside the main loop
    ++n;
  }
  return {b, n, true};
}

}  // namespace hhv::model
