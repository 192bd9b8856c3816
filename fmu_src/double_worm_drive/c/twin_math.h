/* twin_math.h: the arithmetic rules that every C twin of a Python specification shares.
 *
 * One copy of each helper, included by drive_kernel.c, drive_setup.c and (through drive_kernel.h)
 * the native FMUs; static inline, so that a file uses what it needs and nothing clashes with a
 * host's symbols.  The rules make C compute what CPython computes, bit for bit:
 *
 *   - math.sin/cos/tan/exp/sqrt are the libm functions, called one by one; Python raises
 *     ValueError where libm returns NaN for a non-NaN argument (an infinite one), and for
 *     sqrt below zero: here that sets TWIN_DOMAIN_ERROR in *status;
 *   - x ** 2 is float_pow2(): CPython 3.11's float_pow, libm pow through a volatile pointer, so
 *     that no compiler rewrites pow(x, 2.0) as x * x (the two can differ in the last bit);
 *     OverflowError is TWIN_OVERFLOW;
 *   - max(a, b) and min(a, b) are py_max() and py_min(): Python keeps the first argument unless
 *     the second is strictly larger or smaller, unlike fmax/fmin with ties and signed zeros.
 *
 * sin and cos are called directly: GCC may merge a sin/cos pair into one sincos() call, which on
 * glibc gives the same bits as separate calls (the equality tests check it on every run).
 * Python stops at the first exception, so *status keeps the first error (set_error).
 *
 * Needs C99, doubles evaluated in double precision, no -ffast-math and -ffp-contract=off.
 */
#ifndef TWIN_MATH_H
#define TWIN_MATH_H

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>

#if FLT_EVAL_METHOD != 0
#error "the C twins need double expressions evaluated in double precision (SSE2 on x86)"
#endif
#ifdef __FAST_MATH__
#error "the C twins must not be compiled with -ffast-math"
#endif
/* A fused multiply-add rounds once where Python rounds twice.  GCC takes -ffp-contract=off (and
 * ignores this pragma); clang honours the pragma. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

/* The exceptions of Python's float arithmetic, as status codes (0: none). */
#define TWIN_DOMAIN_ERROR 1 /* ValueError("math domain error") */
#define TWIN_OVERFLOW 2     /* OverflowError of float ** */

/* 2 pi, as Python's 2.0 * math.pi */
#define TWIN_TWO_PI (2.0 * 3.141592653589793)

static inline void set_error(int *status, int error)
{
    if (*status == 0)
        *status = error;
}

/* r = f(x) of math.sin/cos/tan: ValueError where libm returns NaN for a non-NaN x. */
static inline double domain_checked(double x, double r, int *status)
{
    if (isnan(r) && !isnan(x))
        set_error(status, TWIN_DOMAIN_ERROR);
    return r;
}

static inline double math_sin(double x, int *status)
{
    return domain_checked(x, sin(x), status);
}

static inline double math_cos(double x, int *status)
{
    return domain_checked(x, cos(x), status);
}

static inline double math_tan(double x, int *status)
{
    return domain_checked(x, tan(x), status);
}

/* math.sqrt: ValueError below zero (-0.0 is fine). */
static inline double math_sqrt(double x, int *status)
{
    if (x < 0.0)
        set_error(status, TWIN_DOMAIN_ERROR);
    return sqrt(x);
}

/* math.exp where it cannot raise (an argument <= 0 or NaN). */
static inline double math_exp(double x)
{
    return exp(x);
}

/* x ** 2 for a float x, as CPython 3.11's float_pow: the special values without libm, then
 * pow(|x|, 2) (even power), and OverflowError when errno reports a range error on a non-zero
 * result (an underflow to zero is not an error). */
static inline double float_pow2(double x, int *status)
{
    static double (*volatile libm_pow)(double, double) = pow;
    double r;
    if (isnan(x))
        return x;
    if (isinf(x))
        return fabs(x);
    if (x == 0.0)
        return 0.0;
    if (x < 0.0)
        x = -x;
    if (x == 1.0)
        return 1.0;
    errno = 0;
    r = libm_pow(x, 2.0);
    if (errno == 0) {
        if (r == HUGE_VAL || r == -HUGE_VAL)
            errno = ERANGE;
    } else if (errno == ERANGE && r == 0.0) {
        errno = 0;
    }
    if (errno != 0)
        set_error(status, TWIN_OVERFLOW);
    return r;
}

/* max(a, b) and min(a, b) of two floats: the first unless the second is strictly beyond it. */
static inline double py_max(double a, double b)
{
    return b > a ? b : a;
}

static inline double py_min(double a, double b)
{
    return b < a ? b : a;
}

/* x limited to [low, high], low winning if low > high (control.industrial.clip). */
static inline double clip(double x, double low, double high)
{
    if (x > high)
        x = high;
    if (x < low)
        x = low;
    return x;
}

/* The nearest whole encoder count [rad] (controller.quantize, control.industrial.quantize). */
static inline double quantize(double angle, int counts_per_rev)
{
    double inc = TWIN_TWO_PI / counts_per_rev;
    return inc * floor(angle / inc + 0.5);
}

/* Bytes of number_text's buffer: "-1.2345678901234567e-308" and its NUL fit. */
#define TWIN_NUMBER_CHARS 32

/* parameters.value_text of a float, the one format of a number in a message, into buf; returns buf.
 * format(x, '.17g') is C's "%.17g" (17 significant digits, exact for every double): "nan" whatever its
 * sign, "inf" and "-inf" whatever the C library, and '.' whatever the locale's radix.  (The win64
 * build defines __USE_MINGW_ANSI_STDIO, for C99 two-digit exponents.) */
static inline const char *number_text(char buf[TWIN_NUMBER_CHARS], double x)
{
    char raw[TWIN_NUMBER_CHARS];
    const char *s;
    size_t j = 0;
    if (isnan(x) || isinf(x))
        return snprintf(buf, TWIN_NUMBER_CHARS, "%s", isnan(x) ? "nan" : x > 0.0 ? "inf" : "-inf"), buf;
    snprintf(raw, sizeof raw, "%.17g", x);
    for (s = raw; *s != '\0'; ++s) {
        if ((*s >= '0' && *s <= '9') || *s == '-' || *s == '+' || *s == 'e') {
            buf[j++] = *s;
        } else {  /* the radix character, perhaps several bytes: a digit always follows it */
            buf[j++] = '.';
            while (s[1] != '\0' && !(s[1] >= '0' && s[1] <= '9'))
                ++s;
        }
    }
    buf[j] = '\0';
    return buf;
}

#endif /* TWIN_MATH_H */
