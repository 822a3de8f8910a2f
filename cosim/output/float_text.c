/* The results table as CSV text, each float exactly as C's and Python's "%.<p>g" writes
 * it (cosim/output/float_text.py compiles this on first use and calls it by ctypes).
 *
 * The fast path: for p <= 15 significant digits, |v| scaled by a power of ten into
 * [10^(p-1), 10^p) in long double (two correctly rounded operations: the power from
 * strtold, one multiply or divide) and rounded to the nearest integer. Whenever the
 * scaled value lies within the operations' error bound of a half (a tie or near one, where
 * the rounding could go either way), and for 16-17 digits, non-finite values or
 * |v| outside 1e-290..1e290, the value goes to snprintf("%.*g"), correctly rounded like
 * Python's repr machinery. The digits are then written as %g does: fixed notation when
 * -4 <= exponent < p, else d.ddde+XX; trailing zeros dropped; nan never signed.
 * Returns the bytes written, -1 if out (cap bytes) is too small, -2 if the C locale's
 * decimal point is not '.' (the caller then formats in Python). */
#include <float.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_POWER 330
static long double powers[MAX_POWER + 1];
static int powers_ready = 0;

static void fill_powers(void) {
    char text[16];
    for (int k = 0; k <= MAX_POWER; k++) {
        snprintf(text, sizeof text, "1e%d", k);
        powers[k] = strtold(text, NULL);
    }
    powers_ready = 1;
}

static int format_slow(char *out, double v, int prec) {
    if (isnan(v)) { memcpy(out, "nan", 3); return 3; }
    return snprintf(out, 32, "%.*g", prec, v);
}

/* v with prec significant digits exactly as C's (and Python's) "%.<prec>g" */
static int format_value(char *out, double v, int prec, long double tolerance) {
    double a = fabs(v);
    if (!(a > 1e-290 && a < 1e290) || tolerance <= 0) return format_slow(out, v, prec);
    int x = (int)floor(log10(a));
    int k = prec - 1 - x;
    long double s = k >= 0 ? (long double)a * powers[k] : (long double)a / powers[-k];
    if (s < powers[prec - 1]) { x--; k++; s = k >= 0 ? (long double)a * powers[k] : (long double)a / powers[-k]; }
    else if (s >= powers[prec]) { x++; k--; s = k >= 0 ? (long double)a * powers[k] : (long double)a / powers[-k]; }
    long double whole = floorl(s);
    long double fraction = s - whole;
    if (fabsl(fraction - 0.5L) < tolerance) return format_slow(out, v, prec);
    uint64_t m = (uint64_t)whole + (fraction > 0.5L);
    if ((long double)m >= powers[prec]) { m /= 10; x++; }
    int digits = prec;
    while (digits > 1 && m % 10 == 0) { m /= 10; digits--; }
    char d[24];
    for (int i = digits - 1; i >= 0; i--) { d[i] = (char)('0' + m % 10); m /= 10; }
    int n = 0;
    if (v < 0) out[n++] = '-';
    if (x < prec && x >= -4) {
        if (x >= 0) {
            int integer = x + 1;
            for (int i = 0; i < integer; i++) out[n++] = i < digits ? d[i] : '0';
            if (digits > integer) {
                out[n++] = '.';
                for (int i = integer; i < digits; i++) out[n++] = d[i];
            }
        } else {
            out[n++] = '0'; out[n++] = '.';
            for (int i = 0; i < -x - 1; i++) out[n++] = '0';
            for (int i = 0; i < digits; i++) out[n++] = d[i];
        }
    } else {
        out[n++] = d[0];
        if (digits > 1) {
            out[n++] = '.';
            for (int i = 1; i < digits; i++) out[n++] = d[i];
        }
        out[n++] = 'e';
        out[n++] = x < 0 ? '-' : '+';
        int e = abs(x);
        if (e >= 100) { out[n++] = (char)('0' + e / 100); e %= 100; out[n++] = (char)('0' + e / 10); }
        else out[n++] = (char)('0' + e / 10);
        out[n++] = (char)('0' + e % 10);
    }
    return n;
}

static long double tolerance_for(int prec) {
    /* the scaled value's error bound (two roundings of the long double) with margin; the
       fast path only where it is well below a half unit */
    long double t = powers[prec] * 16 * LDBL_EPSILON;
    return (prec <= 15 && t < 0.01L) ? (t > 1e-9L ? t : 1e-9L) : 0;
}

/* the power table, filled once when the library is loaded (float_text.py calls it before
 * any formatting, so threads calling cosim_format_rows later only read it) */
__attribute__((visibility("default")))
void cosim_float_text_init(void) {
    if (!powers_ready) fill_powers();
}

__attribute__((visibility("default")))
long cosim_format_rows(const double *table, long rows, long cols, int prec0, int prec,
                       char *out, long cap) {
    struct lconv *lc = localeconv();
    if (lc->decimal_point[0] != '.' || lc->decimal_point[1] != 0) return -2;
    if (!powers_ready) fill_powers();
    long double t0 = tolerance_for(prec0), t = tolerance_for(prec);
    long n = 0;
    for (long r = 0; r < rows; r++) {
        if (cap - n < cols * 32) return -1;
        for (long c = 0; c < cols; c++) {
            double v = table[r * cols + c];
            n += c == 0 ? format_value(out + n, v, prec0, t0) : format_value(out + n, v, prec, t);
            out[n++] = c + 1 == cols ? '\n' : ',';
        }
    }
    return n;
}
