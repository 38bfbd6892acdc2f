/* numtext.c -- rows of doubles as CSV text that reads back to the same doubles, bit for bit.
 *
 * A value with the same bits as the one above it in the previous row (a constant channel, a held
 * segment: a quarter of a typical result) is not formatted again: its text is copied from there.
 * A column alone (kc_format_column, XML) copies a value's text from the value before it.
 *
 * The CSV result writer (kcengine/results/formats/csv.py) turns ~10^6 doubles a test into text;
 * np.savetxt("%.17g") takes ~1 us a value. Here a value a = |x| takes some tens of nanoseconds:
 *
 *   a is scaled to s = a * 10^m with 17 integer digits, s in [1e16, 1e17], in double-double
 *   arithmetic (Dekker's exact product with a tabulated 10^m = hi + lo: relative error < 2^-100);
 *   D = the integer nearest s, and D rounded to 15 and 16 digits, are candidates V; the first V
 *   whose distance to s is below half the gap from a to the next double towards zero (the smaller
 *   of the two gaps), less a margin far above the arithmetic's error, is written, so that any
 *   correctly rounding reader (strtod, Python's float, numpy) returns a again.
 *
 * Seventeen digits always pass (their rounding error is at most 0.5 units of the 17th digit, half
 * the smaller gap at least 0.555 of them). What the fast path does not take (zero, subnormals and
 * values below ~1e-40 or above ~1e40, inf, nan) is
 * written by snprintf("%.17g"), which is exact by the C standard's correctly rounded conversion
 * (glibc): slower, never wrong. The text is Python's float repr layout (fixed for decimal exponents
 * -4 .. 15, else d.ddde+XX) without the ".0" of integral values; nan, inf, -inf, -0 as such.
 *
 * Needs IEEE double arithmetic without contraction into fused multiply-adds (-std=c99 gives
 * -ffp-contract=off in gcc; an FMA would change Dekker's product, not break it, but keep it plain).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define KC_NUMTEXT_ABI 3
#define KC_NUMTEXT_MAX 32 /* bytes a value may take, separator included ("%.17g" needs at most 24) */

#define POW10_MIN (-24)
#define POW10_MAX 60

/* 10^m = hi + lo (hi the double nearest 10^m, lo the double nearest the rest), m = POW10_MIN.. */
static const double POW10[POW10_MAX - POW10_MIN + 1][2] = {
    {0x1.357c299a88ea7p-80, 0x1.a96249354b394p-134}, /* 1e-24 */
    {0x1.82db34012b251p-77, 0x1.13badb829e079p-131}, /* 1e-23 */
    {0x1.e392010175ee6p-74, -0x1.a7566d9cba769p-128}, /* 1e-22 */
    {0x1.2e3b40a0e9b4fp-70, 0x1.f769fb7e0b75ep-124}, /* 1e-21 */
    {0x1.79ca10c924223p-67, 0x1.75447a5d8e536p-121}, /* 1e-20 */
    {0x1.d83c94fb6d2acp-64, 0x1.a52b31e9e3d07p-119}, /* 1e-19 */
    {0x1.2725dd1d243acp-60, -0x1.7c628066e8ceep-114}, /* 1e-18 */
    {0x1.70ef54646d497p-57, -0x1.db7b2080a3029p-111}, /* 1e-17 */
    {0x1.cd2b297d889bcp-54, 0x1.5b4c2ebe68799p-109}, /* 1e-16 */
    {0x1.203af9ee75616p-50, -0x1.937831647f5a0p-104}, /* 1e-15 */
    {0x1.6849b86a12b9bp-47, 0x1.ea70909833de7p-107}, /* 1e-14 */
    {0x1.c25c268497682p-44, -0x1.ecd79a5a0df95p-99}, /* 1e-13 */
    {0x1.19799812dea11p-40, 0x1.97f27f0f6e886p-96}, /* 1e-12 */
    {0x1.5fd7fe1796495p-37, 0x1.7f7bc7b4d28aap-91}, /* 1e-11 */
    {0x1.b7cdfd9d7bdbbp-34, -0x1.20a5465df8d2cp-88}, /* 1e-10 */
    {0x1.12e0be826d695p-30, -0x1.34674bfabb83bp-84}, /* 1e-9 */
    {0x1.5798ee2308c3ap-27, -0x1.03023df2d4c94p-82}, /* 1e-8 */
    {0x1.ad7f29abcaf48p-24, 0x1.5e1e99483b023p-78}, /* 1e-7 */
    {0x1.0c6f7a0b5ed8dp-20, 0x1.b5a63f9a49c2cp-75}, /* 1e-6 */
    {0x1.4f8b588e368f1p-17, -0x1.ee78183f91e64p-71}, /* 1e-5 */
    {0x1.a36e2eb1c432dp-14, -0x1.6a161e4f765fep-68}, /* 1e-4 */
    {0x1.0624dd2f1a9fcp-10, -0x1.89374bc6a7efap-66}, /* 1e-3 */
    {0x1.47ae147ae147bp-7, -0x1.eb851eb851eb8p-63}, /* 1e-2 */
    {0x1.999999999999ap-4, -0x1.999999999999ap-58}, /* 1e-1 */
    {0x1.0000000000000p+0, 0x0.0p+0}, /* 1e0 */
    {0x1.4000000000000p+3, 0x0.0p+0}, /* 1e1 */
    {0x1.9000000000000p+6, 0x0.0p+0}, /* 1e2 */
    {0x1.f400000000000p+9, 0x0.0p+0}, /* 1e3 */
    {0x1.3880000000000p+13, 0x0.0p+0}, /* 1e4 */
    {0x1.86a0000000000p+16, 0x0.0p+0}, /* 1e5 */
    {0x1.e848000000000p+19, 0x0.0p+0}, /* 1e6 */
    {0x1.312d000000000p+23, 0x0.0p+0}, /* 1e7 */
    {0x1.7d78400000000p+26, 0x0.0p+0}, /* 1e8 */
    {0x1.dcd6500000000p+29, 0x0.0p+0}, /* 1e9 */
    {0x1.2a05f20000000p+33, 0x0.0p+0}, /* 1e10 */
    {0x1.74876e8000000p+36, 0x0.0p+0}, /* 1e11 */
    {0x1.d1a94a2000000p+39, 0x0.0p+0}, /* 1e12 */
    {0x1.2309ce5400000p+43, 0x0.0p+0}, /* 1e13 */
    {0x1.6bcc41e900000p+46, 0x0.0p+0}, /* 1e14 */
    {0x1.c6bf526340000p+49, 0x0.0p+0}, /* 1e15 */
    {0x1.1c37937e08000p+53, 0x0.0p+0}, /* 1e16 */
    {0x1.6345785d8a000p+56, 0x0.0p+0}, /* 1e17 */
    {0x1.bc16d674ec800p+59, 0x0.0p+0}, /* 1e18 */
    {0x1.158e460913d00p+63, 0x0.0p+0}, /* 1e19 */
    {0x1.5af1d78b58c40p+66, 0x0.0p+0}, /* 1e20 */
    {0x1.b1ae4d6e2ef50p+69, 0x0.0p+0}, /* 1e21 */
    {0x1.0f0cf064dd592p+73, 0x0.0p+0}, /* 1e22 */
    {0x1.52d02c7e14af6p+76, 0x1.0000000000000p+23}, /* 1e23 */
    {0x1.a784379d99db4p+79, 0x1.0000000000000p+24}, /* 1e24 */
    {0x1.08b2a2c280291p+83, -0x1.b000000000000p+29}, /* 1e25 */
    {0x1.4adf4b7320335p+86, -0x1.1c00000000000p+32}, /* 1e26 */
    {0x1.9d971e4fe8402p+89, -0x1.8c00000000000p+33}, /* 1e27 */
    {0x1.027e72f1f1281p+93, 0x1.8440000000000p+38}, /* 1e28 */
    {0x1.431e0fae6d721p+96, 0x1.f2a8000000000p+42}, /* 1e29 */
    {0x1.93e5939a08ceap+99, -0x1.215c000000000p+44}, /* 1e30 */
    {0x1.f8def8808b024p+102, 0x1.4b26800000000p+48}, /* 1e31 */
    {0x1.3b8b5b5056e17p+106, -0x1.3107f00000000p+52}, /* 1e32 */
    {0x1.8a6e32246c99cp+109, 0x1.82b6140000000p+55}, /* 1e33 */
    {0x1.ed09bead87c03p+112, 0x1.e363990000000p+58}, /* 1e34 */
    {0x1.3426172c74d82p+116, 0x1.5c3c7f4000000p+61}, /* 1e35 */
    {0x1.812f9cf7920e3p+119, -0x1.265a307800000p+65}, /* 1e36 */
    {0x1.e17b84357691bp+122, 0x1.900f436a00000p+68}, /* 1e37 */
    {0x1.2ced32a16a1b1p+126, 0x1.e826288900000p+70}, /* 1e38 */
    {0x1.78287f49c4a1dp+129, 0x1.988becaad0000p+75}, /* 1e39 */
    {0x1.d6329f1c35ca5p+132, -0x1.0151182a7c000p+78}, /* 1e40 */
    {0x1.25dfa371a19e7p+136, -0x1.069578d46c000p+79}, /* 1e41 */
    {0x1.6f578c4e0a061p+139, -0x1.29075ae130e00p+85}, /* 1e42 */
    {0x1.cb2d6f618c879p+142, -0x1.cd24c665f4600p+86}, /* 1e43 */
    {0x1.1efc659cf7d4cp+146, -0x1.c80dbeffee2f0p+92}, /* 1e44 */
    {0x1.66bb7f0435c9ep+149, 0x1.c5eed14016454p+95}, /* 1e45 */
    {0x1.c06a5ec5433c6p+152, 0x1.bb542c80deb48p+95}, /* 1e46 */
    {0x1.18427b3b4a05cp+156, -0x1.babad90bdd33dp+101}, /* 1e47 */
    {0x1.5e531a0a1c873p+159, -0x1.14b4c7a76a406p+105}, /* 1e48 */
    {0x1.b5e7e08ca3a8fp+162, 0x1.a61e066ebb2f9p+108}, /* 1e49 */
    {0x1.11b0ec57e649ap+166, -0x1.782d3bfacb025p+112}, /* 1e50 */
    {0x1.561d276ddfdc0p+169, 0x1.4e3ba83411e91p+112}, /* 1e51 */
    {0x1.aba4714957d30p+172, 0x1.a1ca924116636p+115}, /* 1e52 */
    {0x1.0b46c6cdd6e3ep+176, 0x1.051e9b68adfe2p+119}, /* 1e53 */
    {0x1.4e1878814c9cep+179, -0x1.d73337b7a4d05p+125}, /* 1e54 */
    {0x1.a19e96a19fc41p+182, -0x1.3400169638118p+126}, /* 1e55 */
    {0x1.05031e2503da9p+186, -0x1.b020038778c2cp+132}, /* 1e56 */
    {0x1.4643e5ae44d13p+189, -0x1.1c28046956f37p+135}, /* 1e57 */
    {0x1.97d4df19d6057p+192, 0x1.9ccdfa7c534fcp+138}, /* 1e58 */
    {0x1.fdca16e04b86dp+195, 0x1.0401791b6823bp+141}, /* 1e59 */
    {0x1.3e9e4e4c2f344p+199, 0x1.2280ebb121165p+145}, /* 1e60 */
};

int kc_numtext_abi(void);
size_t kc_numtext_max(void);
int kc_format_double(double x, char *out);
size_t kc_format_rows(const double *first_column, const double *table, size_t rows, size_t cols,
                      char separator, char row_end, size_t *previous, char *out, size_t capacity);
size_t kc_format_column(const double *values, size_t count, size_t stride, size_t per_line, char separator,
                        char line_end, char *out, size_t capacity);

int kc_numtext_abi(void) { return KC_NUMTEXT_ABI; }

size_t kc_numtext_max(void) { return KC_NUMTEXT_MAX; }

static const char PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* The 8 decimal digits of v < 10^8, most significant first: y = v * ceil(2^57 / 10^6) holds v / 10^6
 * with 57 fractional bits; each pair of digits is the integer part, then the fraction times 100. The
 * rounding up errs by less than v * 100^j after j pairs, below the 2^57 * 10^(2j - 6) the j-th pair
 * can bear (every v < 10^8 checked: tests/test_engine_native_loop.py). */
static void digits8(uint32_t v, char *out) {
    const uint64_t fraction = (UINT64_C(1) << 57) - 1;
    uint64_t y = (uint64_t)v * UINT64_C(144115188076);
    memcpy(out, PAIRS + 2 * (y >> 57), 2);
    y = (y & fraction) * 100u;
    memcpy(out + 2, PAIRS + 2 * (y >> 57), 2);
    y = (y & fraction) * 100u;
    memcpy(out + 4, PAIRS + 2 * (y >> 57), 2);
    y = (y & fraction) * 100u;
    memcpy(out + 6, PAIRS + 2 * (y >> 57), 2);
}

/* The 17 digits of d (10^16 <= d < 10^17) with decimal exponent e, trailing zeros dropped; those
 * after the first nd are known to be zeros. The text is built with copies of fixed sizes (no call
 * to memcpy of a length known only here) and out gets KC_NUMTEXT_MAX bytes, the text first. */
static int layout(char *out, int negative, uint64_t d, int e, int nd) {
    char digits[40];
    char text[64];
    uint32_t high = (uint32_t)(d / 100000000u); /* 9 digits */
    uint32_t low = (uint32_t)(d % 100000000u);  /* 8 digits */
    digits[0] = (char)('0' + (int)(high / 100000000u));
    digits8(high % 100000000u, digits + 1);
    digits8(low, digits + 9);
    memset(digits + 17, '0', 16);
    while (nd > 1 && digits[nd - 1] == '0') nd--;
    char *p = text;
    *p = '-';
    p += negative;
    if (e >= -4 && e < 16) {
        if (e < 0) { /* 0.000ddd: "0." and -e - 1 zeros */
            memcpy(p, "0.000", 5);
            p += 1 - e;
            memcpy(p, digits, 17);
            p += nd;
        } else { /* the e + 1 digits before the point (zeros past nd), the point and the rest if any */
            memcpy(p, digits, 16);
            p[e + 1] = '.';
            memcpy(p + e + 2, digits + e + 1, 16);
            p += nd > e + 1 ? nd + 1 : e + 1;
        }
    } else {
        p[0] = digits[0];
        p[1] = '.';
        memcpy(p + 2, digits + 1, 16);
        p += nd > 1 ? nd + 1 : 1;
        *p++ = 'e';
        *p++ = e < 0 ? '-' : '+';
        int ae = e < 0 ? -e : e;
        if (ae >= 100) *p++ = (char)('0' + ae / 100);
        *p++ = (char)('0' + (ae / 10) % 10);
        *p++ = (char)('0' + ae % 10);
    }
    memcpy(out, text, KC_NUMTEXT_MAX);
    return (int)(p - text);
}

/* Dekker's split: a = high + low, each with at most 26 significant bits. */
static void split(double a, double *high, double *low) {
    double t = 134217729.0 * a; /* 2^27 + 1 */
    *high = t - (t - a);
    *low = a - *high;
}

/* a * 10^m as hi + lo (|a| < 2^996, so the split cannot overflow). */
static void scale(double a, int m, double *hi, double *lo) {
    const double *p = POW10[m - POW10_MIN];
    double product = a * p[0];
    double ah, al, ph, pl;
    split(a, &ah, &al);
    split(p[0], &ph, &pl);
    double error = ((ah * ph - product) + ah * pl + al * ph) + al * pl; /* a * p[0] - product, exactly */
    *hi = product;
    *lo = error + a * p[1];
}

/* The multiple of unit nearest s = d + frac (d > 0, |frac| <= 1/2): from s, not from d, whose own
 * rounding could tip a near-tie the wrong way. */
static int64_t nearest(int64_t d, double frac, int64_t unit) {
    int64_t below = d / unit * unit;
    return below + unit * (int64_t)((double)(d - below) + frac >= 0.5 * (double)unit);
}

/* The fast path: the shortest of 15..17 digits proven to round-trip; 0 when it does not apply. */
static int fast_text(double x, char *out) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int biased = (int)((bits >> 52) & 0x7ffu);
    if (biased < 1023 - 130 || biased > 1023 + 130) return 0; /* also zero, subnormal, inf, nan */
    double a = x < 0 ? -x : x;
    int t = (biased - 1023) * 78913; /* 78913 / 2^18 ~ log10(2): e within one of floor(log10(a)) */
    int e = t >= 0 ? t >> 18 : -((-t + 262143) >> 18);
    double hi, lo;
    scale(a, 16 - e, &hi, &lo);
    /* s = hi + lo in [1e16, 1e17), else one decade over (the estimate of e is within one); hi alone
     * can round onto a decade's edge (as for 1e-29 = 9.99999999999999943e-30), hence lo's sign */
    if (hi > 1e17 || (hi == 1e17 && lo >= 0)) {
        e++;
        scale(a, 16 - e, &hi, &lo);
    } else if (hi < 1e16 || (hi == 1e16 && lo < 0)) {
        e--;
        scale(a, 16 - e, &hi, &lo);
    }
    /* hi >= 1e16 - 2 > 2^53 is an integer; lo is within a few units */
    int64_t k = (int64_t)(lo + (lo >= 0 ? 0.5 : -0.5));
    double frac = lo - (double)k; /* s - D */
    int64_t d17 = (int64_t)hi + k;
    if (d17 < 10000000000000000 || d17 > 100000000000000000) return 0; /* not expected */
    /* half the gap towards zero, in units of the 17th digit: 2^(biased - 1076) * 10^m, a quarter of
     * an ulp of a power of two (whose lower neighbour is nearer) */
    uint64_t mantissa = bits & 0xfffffffffffffu;
    uint64_t gap_bits = (uint64_t)(biased - (mantissa == 0 ? 54 : 53)) << 52; /* 2^(biased-1023-53 or -54) */
    double half_gap;
    memcpy(&half_gap, &gap_bits, sizeof half_gap);
    half_gap *= POW10[16 - e - POW10_MIN][0];
    double limit = half_gap - 1e-6; /* the arithmetic errs by < 1e-12 units here */
    /* all three candidates, then the shortest that passes, without branches: which one passes is as
     * good as random (16 and 17 digits about equally often), so a branch on it is mispredicted half
     * the time */
    int64_t v15 = nearest(d17, frac, 100);
    int64_t v16 = nearest(d17, frac, 10);
    double off15 = (double)(v15 - d17) - frac; /* V - s */
    double off16 = (double)(v16 - d17) - frac;
    int ok15 = (off15 < limit) & (-off15 < limit);
    int ok16 = (off16 < limit) & (-off16 < limit);
    int ok17 = (-frac < limit) & (frac < limit);
    if (!(ok15 | ok16 | ok17)) return 0; /* not expected: the exact slow path */
    int64_t v = ok15 ? v15 : ok16 ? v16 : d17;
    int nd = ok15 ? 15 : ok16 ? 16 : 17;
    if (v == 100000000000000000) { /* rounded up to 10^17: the next decade */
        v = 10000000000000000;
        e++;
    }
    return layout(out, x < 0, (uint64_t)v, e, nd);
}

/* x as text into out (at least KC_NUMTEXT_MAX bytes); returns its length (no terminating NUL). */
int kc_format_double(double x, char *out) {
    int len = fast_text(x, out);
    if (len > 0) return len;
    if (x == 0) { /* constant channels are often zero: not through snprintf */
        if (signbit(x)) {
            memcpy(out, "-0", 2);
            return 2;
        }
        out[0] = '0';
        return 1;
    }
    if (x != x) {
        memcpy(out, "nan", 3);
        return 3;
    }
    if (x > 1.7976931348623157e308 || x < -1.7976931348623157e308) {
        if (x < 0) {
            memcpy(out, "-inf", 4);
            return 4;
        }
        memcpy(out, "inf", 3);
        return 3;
    }
    char text[KC_NUMTEXT_MAX];
    len = snprintf(text, sizeof text, "%.17g", x);
    if (len <= 0 || len >= KC_NUMTEXT_MAX) return 0; /* cannot happen for a finite double */
    memcpy(out, text, (size_t)len);
    return len;
}

/* Rows of text: first_column[i] (when not NULL), then table[i * cols .. i * cols + cols - 1] (C order),
 * separated by `separator` and ended by `row_end` (',' and '\n' for CSV). `previous` (NULL: none)
 * holds 2 * cols entries: where each table column's text of the row before starts in `out` and its
 * length; a value with the bits of the one above it is copied from there (from the second row of a
 * call on: the first row of each call is formatted whole). Returns the bytes written, or (size_t)-1
 * when capacity is below rows * (cols + 1) * KC_NUMTEXT_MAX (nothing is written then). */
size_t kc_format_rows(const double *first_column, const double *table, size_t rows, size_t cols,
                      char separator, char row_end, size_t *previous, char *out, size_t capacity) {
    size_t per_row = cols + (first_column != NULL ? 1u : 0u);
    if (per_row == 0 || (rows != 0 && capacity / rows / per_row < KC_NUMTEXT_MAX)) return (size_t)-1;
    char *p = out;
    for (size_t i = 0; i < rows; i++) {
        const double *row = table + i * cols;
        if (first_column != NULL) {
            p += kc_format_double(first_column[i], p);
            *p++ = separator;
        }
        if (previous != NULL && i > 0) {
            for (size_t j = 0; j < cols; j++) {
                size_t start = (size_t)(p - out);
                size_t len;
                uint64_t bits, above;
                memcpy(&bits, row + j, sizeof bits);
                memcpy(&above, row + j - cols, sizeof above);
                if (bits == above) { /* same bits: same text (-0 and nan included) */
                    len = previous[2 * j + 1];
                    memcpy(p, out + previous[2 * j], len);
                } else {
                    len = (size_t)kc_format_double(row[j], p);
                }
                previous[2 * j] = start;
                previous[2 * j + 1] = len;
                p += len;
                *p++ = separator;
            }
        } else {
            for (size_t j = 0; j < cols; j++) {
                size_t len = (size_t)kc_format_double(row[j], p);
                if (previous != NULL) {
                    previous[2 * j] = (size_t)(p - out);
                    previous[2 * j + 1] = len;
                }
                p += len;
                *p++ = separator;
            }
        }
        p[-1] = row_end;
    }
    return (size_t)(p - out);
}

/* One column of a table as text: values[0], values[stride], ... (count values), `per_line` a line,
 * separated by `separator`, lines ended by `line_end` (none after the last value): a channel's samples
 * in the XML result file. A value with the bits of the one before it (a constant channel, a held
 * segment) is copied from that one's text. Returns the bytes written, or (size_t)-1 when capacity is
 * below count * KC_NUMTEXT_MAX or per_line is 0 (nothing is written then). */
size_t kc_format_column(const double *values, size_t count, size_t stride, size_t per_line, char separator,
                        char line_end, char *out, size_t capacity) {
    if (per_line == 0 || capacity / KC_NUMTEXT_MAX < count) return (size_t)-1;
    char *p = out;
    const char *last = out;
    size_t last_len = 0;
    uint64_t last_bits = 0;
    for (size_t i = 0; i < count; i++) {
        double x = values[i * stride];
        uint64_t bits;
        memcpy(&bits, &x, sizeof bits);
        if (i > 0) *p++ = (i % per_line == 0) ? line_end : separator;
        if (i > 0 && bits == last_bits) { /* same bits: same text (-0 and nan included) */
            memcpy(p, last, last_len);
        } else {
            last_len = (size_t)kc_format_double(x, p);
            last_bits = bits;
        }
        last = p;
        p += last_len;
    }
    return (size_t)(p - out);
}
