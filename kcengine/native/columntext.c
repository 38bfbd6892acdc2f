/* columntext.c -- the samples of the XML result file, columns and the document text between them,
 * written to a file descriptor in one call.
 *
 * The XML writer (kcengine/results/formats/xml.py) serializes its document with a placeholder for
 * each column of numbers (time, every channel, every input), then writes the pieces between them and
 * the columns' text (numtext.c's kc_format_column, `per_line` values a line) in turn: ~180 columns
 * and ~18 MB for test 4.1. Made here in one buffer that stays in the cache and written from it in
 * large writes, Python does not touch a column.
 */
#include <errno.h>
#include <stddef.h>
#include <string.h>
#include <unistd.h>

size_t kc_format_column(const double *values, size_t count, size_t stride, size_t per_line, char separator,
                        char line_end, char *out, size_t capacity); /* numtext.c */
size_t kc_numtext_max(void);

#define SCRATCH_VALUES 2048 /* a strided column's part gathered at a time (16 KiB: in L1) */

/* All of data[0 .. size - 1] to fd; 0, or the errno of the write that failed. */
static int write_all(int fd, const char *data, size_t size) {
    while (size > 0) {
        ssize_t n = write(fd, data, size);
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno ? errno : EIO;
        }
        if (n == 0) return EIO; /* no progress: a full device that does not say so */
        data += n;
        size -= (size_t)n;
    }
    return 0;
}

/* The least buffer kc_write_columns takes: a line of `per_line` values and its line end. */
size_t kc_columns_buffer_min(size_t per_line) { return per_line * kc_numtext_max() + 1; }

/* Into fd: piece 0, column 0, piece 1, column 1, ..., column n_columns - 1, piece n_columns. Column c
 * is columns[c][k * strides[c]] for k = 0 .. counts[c] - 1 as kc_format_column writes it (a column of
 * a row-major table is gathered a part at a time into a contiguous scratch first: reading it in
 * place, one value a cache line between the digits, cost ~20 % more); piece i is
 * pieces[piece_ends[i - 1] .. piece_ends[i] - 1] (piece_ends[-1] being 0). The text is made in
 * buffer (capacity bytes, at least kc_columns_buffer_min) and written when it is full. Returns 0, the
 * errno of a failed write (nothing more is written; what was is in the file), or -1 when capacity is
 * too small or per_line is 0 (nothing is written). */
int kc_write_columns(int fd, const double *const *columns, const size_t *counts, const size_t *strides,
                     size_t n_columns, const char *pieces, const size_t *piece_ends, size_t per_line, char separator,
                     char line_end, char *buffer, size_t capacity) {
    const size_t max = kc_numtext_max();
    if (per_line == 0 || capacity < kc_columns_buffer_min(per_line)) return -1;
    double scratch[SCRATCH_VALUES];
    size_t used = 0;
    int status = 0;
    size_t piece_start = 0;
    for (size_t c = 0; c <= n_columns; c++) {
        const char *piece = pieces + piece_start;
        size_t piece_len = piece_ends[c] - piece_start;
        piece_start = piece_ends[c];
        if (piece_len > capacity - used) { /* the buffer first, then a piece too long for it as it is */
            if ((status = write_all(fd, buffer, used)) != 0) return status;
            used = 0;
            if (piece_len > capacity) {
                if ((status = write_all(fd, piece, piece_len)) != 0) return status;
                piece_len = 0;
            }
        }
        memcpy(buffer + used, piece, piece_len);
        used += piece_len;
        if (c == n_columns) break;
        const size_t count = counts[c];
        for (size_t start = 0; start < count;) {
            /* whole lines that fit after a line end (the end of the line before this part) */
            size_t room = (capacity - used) > 0 ? (capacity - used - 1) / max / per_line * per_line : 0;
            if (room == 0) {
                if ((status = write_all(fd, buffer, used)) != 0) return status;
                used = 0;
                continue;
            }
            size_t n = count - start < room ? count - start : room;
            const double *values = columns[c] + start * strides[c];
            size_t stride = strides[c];
            if (stride != 1 && per_line <= SCRATCH_VALUES) {
                size_t most = SCRATCH_VALUES / per_line * per_line; /* whole lines again */
                if (n > most) n = most;
                for (size_t k = 0; k < n; k++) scratch[k] = values[k * stride];
                values = scratch;
                stride = 1;
            }
            if (start > 0) buffer[used++] = line_end;
            used += kc_format_column(values, n, stride, per_line, separator, line_end, buffer + used, capacity - used);
            start += n;
        }
    }
    return write_all(fd, buffer, used);
}
