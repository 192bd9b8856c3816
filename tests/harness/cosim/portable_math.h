/* Test only: sin, cos, tan, exp and pow from + - * / and exact library calls (floor, frexp, ldexp).
 *
 * tests/harness/cosim/test_win64.py force-includes this header (-include) into the native FMU
 * sources, once for linux64 (gcc, glibc) and once for win64 (mingw, msvcrt under wine), so that the
 * two binaries use the same math with the same rounding.  Their trajectories must then agree bit
 * for bit: any remaining difference would be the compilers', the ABI's or this project's code,
 * not the C runtime's libm (whose sin, cos and pow round differently from glibc's in the last bit
 * for some arguments; the test measures that too).  Accuracy is about 1e-15 relative: enough for a
 * trajectory, and beside the point, which is that every operation is IEEE-754 basic arithmetic.
 * The shipped FMUs never include it.
 */
#ifndef PORTABLE_MATH_H
#define PORTABLE_MATH_H

#include <math.h>

static inline double pm_poly_sin(double r) /* r in [-pi/4, pi/4] */
{
    double r2 = r * r, term = r, sum = r;
    int n;
    for (n = 1; n <= 11; ++n) {
        term = -term * r2 / ((2.0 * n) * (2.0 * n + 1.0));
        sum = sum + term;
    }
    return sum;
}

static inline double pm_poly_cos(double r)
{
    double r2 = r * r, term = 1.0, sum = 1.0;
    int n;
    for (n = 1; n <= 11; ++n) {
        term = -term * r2 / ((2.0 * n - 1.0) * (2.0 * n));
        sum = sum + term;
    }
    return sum;
}

/* x = q pi/2 + r, with pi/2 split in three parts (Cody-Waite); fine for the |x| this model sees. */
static inline double pm_reduce(double x, long *q)
{
    const double pio2_1 = 1.57079632673412561417e+00, pio2_2 = 6.07710050650619224932e-11,
                 pio2_3 = 2.02226624879595063154e-21;
    double k = floor(x * 0.63661977236758134308 + 0.5);
    *q = (long)fmod(k, 4.0);
    if (*q < 0) *q += 4;
    return ((x - k * pio2_1) - k * pio2_2) - k * pio2_3;
}

static inline double pm_sin(double x)
{
    long q;
    double r;
    if (!(x - x == 0.0)) return x - x; /* NaN for inf and NaN */
    r = pm_reduce(x, &q);
    switch (q) {
    case 0: return pm_poly_sin(r);
    case 1: return pm_poly_cos(r);
    case 2: return -pm_poly_sin(r);
    default: return -pm_poly_cos(r);
    }
}

static inline double pm_cos(double x)
{
    long q;
    double r;
    if (!(x - x == 0.0)) return x - x;
    r = pm_reduce(x, &q);
    switch (q) {
    case 0: return pm_poly_cos(r);
    case 1: return -pm_poly_sin(r);
    case 2: return -pm_poly_cos(r);
    default: return pm_poly_sin(r);
    }
}

static inline double pm_tan(double x) { return pm_sin(x) / pm_cos(x); }

static inline double pm_exp(double x)
{
    const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
    double k, r, term = 1.0, sum = 1.0;
    int n;
    if (x != x) return x;
    if (x > 709.78) return HUGE_VAL;
    if (x < -745.2) return 0.0;
    k = floor(x * 1.44269504088896338700 + 0.5);
    r = (x - k * ln2_hi) - k * ln2_lo;
    for (n = 1; n <= 14; ++n) {
        term = term * r / n;
        sum = sum + term;
    }
    return ldexp(sum, (int)k);
}

static inline double pm_log(double x) /* x > 0, finite */
{
    int e, n;
    double m = frexp(x, &e), s, s2, term, sum;
    if (m < 0.70710678118654752440) {
        m = 2.0 * m;
        e -= 1;
    }
    s = (m - 1.0) / (m + 1.0); /* log m = 2 atanh s, |s| < 0.172 */
    s2 = s * s, term = s, sum = s;
    for (n = 1; n <= 12; ++n) {
        term = term * s2;
        sum = sum + term / (2.0 * n + 1.0);
    }
    return 2.0 * sum + e * 6.93147180559945309417e-01;
}

static inline double pm_pow(double x, double y)
{
    double r = 1.0, b = x;
    long n;
    if (x != x || y != y) return x + y;
    if (y == floor(y) && fabs(y) <= 64.0) { /* integer powers by squaring */
        n = (long)fabs(y);
        for (; n; n >>= 1, b = b * b)
            if (n & 1) r = r * b;
        return y < 0 ? 1.0 / r : r;
    }
    if (x < 0.0) return (x - x) / (x - x); /* NaN, as libm for a negative base and a fractional power */
    if (x == 0.0) return y > 0 ? 0.0 : HUGE_VAL;
    if (x == HUGE_VAL) return y > 0 ? HUGE_VAL : 0.0;
    return pm_exp(y * pm_log(x));
}

#define sin pm_sin
#define cos pm_cos
#define tan pm_tan
#define exp pm_exp
#define pow pm_pow

#endif
