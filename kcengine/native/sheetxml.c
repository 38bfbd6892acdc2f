/* sheetxml.c -- rows of doubles as worksheet XML (<row> and <c> elements of an .xlsx sheet part).
 *
 * A channel sheet is ~10^6 numbers a test; its XML is mostly "<c><v>text</v></c>". The number text
 * is numtext.c's kc_format_double (the shortest text that reads back bit for bit); a value with the
 * bits of the one above it copies that text, as kc_format_rows does. A cell carries its reference
 * (r="B7") only where a reader could not infer it: the first cell of a row not starting in column A
 * and the cell after an empty one. NaN and +-inf are empty cells (Excel holds neither); negative
 * zero is "-0.0" ("-0" reads back as the integer 0 in some readers, losing the sign).
 */
#include <stdint.h>
#include <string.h>

#define KC_SHEETXML_ABI 4
#define EXP_MASK 0x7ff0000000000000u
#define NEG_ZERO 0x8000000000000000u

int kc_format_double(double x, char *out); /* numtext.c: writes up to kc_numtext_max() bytes */
size_t kc_numtext_max(void);

int kc_sheetxml_abi(void) { return KC_SHEETXML_ABI; }

/* Clear the upper halves of the AVX registers (vzeroupper) where the CPU has them. ISA-L's deflate
 * leaves them dirty; until cleared, every legacy-SSE instruction after it (this file's and numtext.c's
 * double arithmetic, the FMU's, Python's floats) pays the AVX-SSE transition: measured 3.5x slower
 * number text. The caller clears them after each deflate call. */
void kc_clear_upper(void) {
#if defined(__x86_64__) && defined(__GNUC__)
    static int has_avx = -1;
    if (has_avx < 0) has_avx = __builtin_cpu_supports("avx") ? 1 : 0;
    if (has_avx) __asm__ volatile("vzeroupper" ::: "memory");
#endif
}

/* Bytes a row of `cols` cells may take. */
size_t kc_sheetxml_row_max(size_t cols) {
    /* <c r="XFD1048576" + s="4294967295" + ><v> + number + </v></c> ; <row r="1048576"> ... </row> */
    return cols * (17 + 15 + 4 + kc_numtext_max() + 8) + 17 + 6;
}

/* Bytes a CSV line of `cols` numbers may take. */
size_t kc_sheetcsv_row_max(size_t cols) { return cols * (kc_numtext_max() + 1) + 1; }

static char *put(char *p, const char *s, size_t n) {
    memcpy(p, s, n);
    return p + n;
}

static char *put_uint(char *p, size_t v) {
    char digits[24];
    int n = 0;
    do {
        digits[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    while (n) *p++ = digits[--n];
    return p;
}

static char *put_column(char *p, size_t col) { /* 1 -> A, 27 -> AA */
    char letters[8];
    int n = 0;
    while (col > 0) {
        size_t rest = (col - 1) % 26;
        letters[n++] = (char)('A' + rest);
        col = (col - 1) / 26;
    }
    while (n) *p++ = letters[--n];
    return p;
}

/* Rows table[i * cols .. i * cols + cols - 1], i < rows, as <row r="row0 + i"> elements, their cells
 * from column col0 on, the cells of column j with the cell format xf[j] (s="3"; 0: none). `previous`
 * (2 * cols entries) remembers each column's text of the row before within this call. `all_refs`
 * nonzero writes every cell's reference (to measure what leaving them out saves). `csv` (NULL: none)
 * gets the same rows' first `csv_cols` values as CSV lines, each number's text the one the cell got
 * (formatted once for both), as numtext.c's kc_format_rows writes them: -0 as "-0", NaN and +-inf as
 * "nan", "inf", "-inf"; `*csv_written` its bytes. Returns the bytes of XML written, or (size_t)-1 when
 * capacity is below rows * kc_sheetxml_row_max(cols) or csv_capacity below rows * kc_sheetcsv_row_max
 * (nothing written). */
static size_t rows_text(const double *table, size_t rows, size_t cols, size_t row0, size_t col0, const uint32_t *xf,
                        int all_refs, size_t *previous, char *out, size_t capacity, size_t csv_cols, char *csv,
                        size_t csv_capacity, size_t *csv_written) {
    size_t per_row = kc_sheetxml_row_max(cols);
    if (rows != 0 && capacity / rows < per_row) return (size_t)-1;
    if (csv != NULL && (csv_cols > cols || (rows != 0 && csv_capacity / rows < kc_sheetcsv_row_max(csv_cols))))
        return (size_t)-1;
    char *p = out;
    char *q = csv;
    for (size_t i = 0; i < rows; i++) {
        const double *row = table + i * cols;
        size_t r = row0 + i;
        p = put(p, "<row r=\"", 8);
        p = put_uint(p, r);
        p = put(p, "\">", 2);
        int need_ref = col0 > 1;
        for (size_t j = 0; j < cols; j++) {
            int to_csv = q != NULL && j < csv_cols;
            uint64_t bits;
            memcpy(&bits, row + j, sizeof bits);
            if ((bits & EXP_MASK) == EXP_MASK) { /* nan, inf: an empty cell */
                need_ref = 1;
                previous[2 * j + 1] = 0;
                if (to_csv) {
                    q += kc_format_double(row[j], q);
                    *q++ = ',';
                }
                continue;
            }
            if (need_ref || all_refs) {
                p = put(p, "<c r=\"", 6);
                p = put_column(p, col0 + j);
                p = put_uint(p, r);
                *p++ = '"';
                need_ref = 0;
            } else {
                p = put(p, "<c", 2);
            }
            if (xf[j] != 0) {
                p = put(p, " s=\"", 4);
                p = put_uint(p, xf[j]);
                *p++ = '"';
            }
            p = put(p, "><v>", 4);
            size_t start = (size_t)(p - out);
            size_t len;
            uint64_t above = 0;
            if (i > 0) memcpy(&above, row + j - cols, sizeof above);
            if (i > 0 && bits == above && previous[2 * j + 1] != 0) { /* same bits: same text */
                len = previous[2 * j + 1];
                memcpy(p, out + previous[2 * j], len);
            } else if (bits == NEG_ZERO) {
                len = 4;
                memcpy(p, "-0.0", 4);
            } else {
                len = (size_t)kc_format_double(row[j], p);
            }
            if (to_csv) {
                if (bits == NEG_ZERO) {
                    q = put(q, "-0", 2);
                } else {
                    q = put(q, p, len);
                }
                *q++ = ',';
            }
            previous[2 * j] = start;
            previous[2 * j + 1] = len;
            p += len;
            p = put(p, "</v></c>", 8);
        }
        p = put(p, "</row>", 6);
        if (q != NULL && csv_cols > 0) q[-1] = '\n';
    }
    if (csv_written != NULL) *csv_written = q == NULL ? 0 : (size_t)(q - csv);
    return (size_t)(p - out);
}

size_t kc_sheet_rows(const double *table, size_t rows, size_t cols, size_t row0, size_t col0, const uint32_t *xf,
                     int all_refs, size_t *previous, char *out, size_t capacity) {
    return rows_text(table, rows, cols, row0, col0, xf, all_refs, previous, out, capacity, 0, NULL, 0, NULL);
}

/* kc_sheet_rows and, from the same number text, the CSV lines of the first csv_cols columns (see rows_text). */
size_t kc_sheet_csv_rows(const double *table, size_t rows, size_t cols, size_t row0, size_t col0, const uint32_t *xf,
                         int all_refs, size_t *previous, char *out, size_t capacity, size_t csv_cols, char *csv,
                         size_t csv_capacity, size_t *csv_written) {
    if (csv == NULL) return (size_t)-1;
    return rows_text(table, rows, cols, row0, col0, xf, all_refs, previous, out, capacity, csv_cols, csv,
                     csv_capacity, csv_written);
}
