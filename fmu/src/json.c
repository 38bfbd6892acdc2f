/* json.c -- a small strict JSON parser (RFC 8259) into a caller-provided pool; see json.h. */
#include "json.h"

#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define KC_JSON_MAX_TEXT ((size_t)(INT_MAX / 4))
#define KC_JSON_EXP_SATURATION 100000000L /* exponents beyond this give 0 or infinity anyway */

typedef struct Parser {
    KcJsonDoc *doc;
    const unsigned char *s;
    size_t len;
    size_t pos;
    int max_depth;
    KcJsonError *err;
} Parser;

static int parse_value(Parser *p, int parent, int depth, int *out);

#if defined(__GNUC__)
static int fail(Parser *p, size_t at, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
#endif

/* Records the first (and only) error of a parse; always returns -1. */
static int fail(Parser *p, size_t at, const char *fmt, ...)
{
    va_list ap;
    if (p->err != NULL) {
        p->err->offset = at;
        va_start(ap, fmt);
        vsnprintf(p->err->message, sizeof p->err->message, fmt, ap);
        va_end(ap);
    }
    return -1;
}

static int is_digit(unsigned c)
{
    return c >= '0' && c <= '9';
}

static int is_word_char(unsigned c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c) || c == '_';
}

/* Length of the valid UTF-8 sequence at s[0..n) (s[0] >= 0x80), 0 if it is not valid UTF-8
 * (overlong forms, surrogates and code points above U+10FFFF are invalid). */
static size_t utf8_length(const unsigned char *s, size_t n)
{
    unsigned c = s[0];
    unsigned lo = 0x80u;
    unsigned hi = 0xBFu;
    size_t need;
    size_t i;
    if (c >= 0xC2u && c <= 0xDFu) {
        need = 1;
    } else if (c == 0xE0u) {
        need = 2;
        lo = 0xA0u;
    } else if ((c >= 0xE1u && c <= 0xECu) || c == 0xEEu || c == 0xEFu) {
        need = 2;
    } else if (c == 0xEDu) {
        need = 2;
        hi = 0x9Fu;
    } else if (c == 0xF0u) {
        need = 3;
        lo = 0x90u;
    } else if (c >= 0xF1u && c <= 0xF3u) {
        need = 3;
    } else if (c == 0xF4u) {
        need = 3;
        hi = 0x8Fu;
    } else {
        return 0;
    }
    if (n < need + 1 || s[1] < lo || s[1] > hi) {
        return 0;
    }
    for (i = 2; i <= need; i++) {
        if (s[i] < 0x80u || s[i] > 0xBFu) {
            return 0;
        }
    }
    return need + 1;
}

/* Decodes a valid UTF-8 sequence of length n to its code point. */
static unsigned long utf8_decode(const unsigned char *s, size_t n)
{
    unsigned long cp;
    size_t i;
    if (n == 2) {
        cp = s[0] & 0x1Fu;
    } else if (n == 3) {
        cp = s[0] & 0x0Fu;
    } else {
        cp = s[0] & 0x07u;
    }
    for (i = 1; i < n; i++) {
        cp = (cp << 6) | (s[i] & 0x3Fu);
    }
    return cp;
}

static size_t utf8_encode(unsigned long cp, char out[4])
{
    if (cp < 0x80u) {
        out[0] = (char)cp;
        return 1;
    }
    if (cp < 0x800u) {
        out[0] = (char)(0xC0u | (cp >> 6));
        out[1] = (char)(0x80u | (cp & 0x3Fu));
        return 2;
    }
    if (cp < 0x10000u) {
        out[0] = (char)(0xE0u | (cp >> 12));
        out[1] = (char)(0x80u | ((cp >> 6) & 0x3Fu));
        out[2] = (char)(0x80u | (cp & 0x3Fu));
        return 3;
    }
    out[0] = (char)(0xF0u | (cp >> 18));
    out[1] = (char)(0x80u | ((cp >> 12) & 0x3Fu));
    out[2] = (char)(0x80u | ((cp >> 6) & 0x3Fu));
    out[3] = (char)(0x80u | (cp & 0x3Fu));
    return 4;
}

/* "end of input", "'x'", "U+201C" or "byte 0xFF": what the parser found at a position. */
static const char *describe_at(const Parser *p, size_t at, char *buf, size_t n)
{
    unsigned c;
    size_t u;
    if (at >= p->len) {
        return "end of input";
    }
    c = p->s[at];
    if (c == '\'') {
        snprintf(buf, n, "\"'\"");
    } else if (c >= 0x20u && c < 0x7Fu) {
        snprintf(buf, n, "'%c'", (char)c);
    } else if (c >= 0x80u && (u = utf8_length(p->s + at, p->len - at)) > 0) {
        snprintf(buf, n, "U+%04lX", utf8_decode(p->s + at, u));
    } else {
        snprintf(buf, n, "byte 0x%02X", c);
    }
    return buf;
}

static int line_of(const Parser *p, size_t offset)
{
    int line;
    int column;
    kc_json_position((const char *)p->s, p->len, offset, &line, &column);
    return line;
}

static void skip_ws(Parser *p)
{
    while (p->pos < p->len) {
        unsigned c = p->s[p->pos];
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r') {
            break;
        }
        p->pos++;
    }
}

static int reserve(Parser *p, size_t n, size_t at)
{
    KcJsonDoc *d = p->doc;
    if (d->char_cap - d->char_len < n) {
        return fail(p, at, "out of string space (the character pool holds %lu bytes)",
                    (unsigned long)d->char_cap);
    }
    return 0;
}

static int new_node(Parser *p, KcJsonType type, size_t at, int parent, int *out)
{
    KcJsonDoc *d = p->doc;
    KcJsonNode *n;
    if (d->node_count >= d->node_cap) {
        return fail(p, at, "too many values (the node pool holds %lu)", (unsigned long)d->node_cap);
    }
    n = &d->nodes[d->node_count];
    n->number = 0.0;
    n->type = type;
    n->boolean = 0;
    n->str = -1;
    n->str_len = 0;
    n->key = -1;
    n->key_len = 0;
    n->offset = (int)at;
    n->parent = parent;
    n->first = -1;
    n->next = -1;
    n->count = 0;
    n->hash_next = -1;
    /* hash_head is not touched: it belongs to the hash table, not to this node */
    *out = (int)d->node_count;
    d->node_count++;
    return 0;
}

/* Appends child to the elements/members of parent; *last is the previous child (-1 for none). */
static void link_child(KcJsonDoc *d, int parent, int *last, int child)
{
    if (*last < 0) {
        d->nodes[parent].first = child;
    } else {
        d->nodes[*last].next = child;
    }
    *last = child;
    d->nodes[parent].count++;
}

/* FNV-1a over the parent index and the member name. */
static unsigned long hash_member(int parent, const char *name, size_t len)
{
    unsigned long h = 2166136261ul;
    unsigned long v = (unsigned long)(unsigned)parent;
    size_t i;
    for (i = 0; i < 4; i++) {
        h = ((h ^ ((v >> (8 * i)) & 0xFFul)) * 16777619ul) & 0xFFFFFFFFul;
    }
    for (i = 0; i < len; i++) {
        h = ((h ^ (unsigned char)name[i]) * 16777619ul) & 0xFFFFFFFFul;
    }
    return h;
}

static int find_member(const KcJsonDoc *d, int obj, const char *name, size_t len)
{
    int i;
    if (d->n_buckets == 0) {
        return -1;
    }
    i = d->nodes[hash_member(obj, name, len) % d->n_buckets].hash_head;
    while (i >= 0) {
        const KcJsonNode *n = &d->nodes[i];
        if (n->parent == obj && (size_t)n->key_len == len && memcmp(d->chars + n->key, name, len) == 0) {
            return i;
        }
        i = n->hash_next;
    }
    return -1;
}

static void insert_member(KcJsonDoc *d, int child)
{
    KcJsonNode *n = &d->nodes[child];
    size_t b = hash_member(n->parent, d->chars + n->key, (size_t)n->key_len) % d->n_buckets;
    n->hash_next = d->nodes[b].hash_head;
    d->nodes[b].hash_head = child;
}

static int hex4(const unsigned char *s, unsigned long *out)
{
    unsigned long v = 0;
    int i;
    for (i = 0; i < 4; i++) {
        unsigned c = s[i];
        unsigned d;
        if (is_digit(c)) {
            d = c - '0';
        } else if (c >= 'a' && c <= 'f') {
            d = c - 'a' + 10;
        } else if (c >= 'A' && c <= 'F') {
            d = c - 'A' + 10;
        } else {
            return -1;
        }
        v = (v << 4) | d;
    }
    *out = v;
    return 0;
}

/* One escape sequence at p->pos (a backslash) inside the string that starts at start. */
static int parse_escape(Parser *p, size_t start)
{
    KcJsonDoc *d = p->doc;
    size_t at = p->pos;
    char out[4];
    size_t n = 1;
    unsigned long cp = 0;
    unsigned long lo = 0;
    char buf[32];
    if (at + 1 >= p->len) {
        return fail(p, start, "unterminated string (no closing '\"' before the end of the input)");
    }
    switch (p->s[at + 1]) {
    case '"': out[0] = '"'; break;
    case '\\': out[0] = '\\'; break;
    case '/': out[0] = '/'; break;
    case 'b': out[0] = '\b'; break;
    case 'f': out[0] = '\f'; break;
    case 'n': out[0] = '\n'; break;
    case 'r': out[0] = '\r'; break;
    case 't': out[0] = '\t'; break;
    case 'u':
        if (at + 6 > p->len || hex4(p->s + at + 2, &cp) != 0) {
            return fail(p, at, "invalid \\u escape in a string (expected 4 hex digits)");
        }
        if (cp >= 0xD800u && cp <= 0xDBFFu) {
            if (at + 12 > p->len || p->s[at + 6] != '\\' || p->s[at + 7] != 'u' ||
                hex4(p->s + at + 8, &lo) != 0 || lo < 0xDC00u || lo > 0xDFFFu) {
                return fail(p, at, "unpaired UTF-16 surrogate \\u%04lX in a string "
                            "(a high surrogate must be followed by a \\uDC00-\\uDFFF escape)", cp);
            }
            cp = 0x10000u + ((cp - 0xD800u) << 10) + (lo - 0xDC00u);
            p->pos = at + 12;
        } else if (cp >= 0xDC00u && cp <= 0xDFFFu) {
            return fail(p, at, "unpaired UTF-16 surrogate \\u%04lX in a string "
                        "(a low surrogate without a high one before it)", cp);
        } else {
            p->pos = at + 6;
        }
        n = utf8_encode(cp, out);
        if (reserve(p, n, at) != 0) {
            return -1;
        }
        memcpy(d->chars + d->char_len, out, n);
        d->char_len += n;
        return 0;
    default:
        return fail(p, at, "invalid escape: '\\' followed by %s in a string "
                    "(allowed: \\\" \\\\ \\/ \\b \\f \\n \\r \\t \\uXXXX)",
                    describe_at(p, at + 1, buf, sizeof buf));
    }
    p->pos = at + 2;
    if (reserve(p, 1, at) != 0) {
        return -1;
    }
    d->chars[d->char_len++] = out[0];
    return 0;
}

/* A string at p->pos (the opening quote), decoded into the character pool. */
static int parse_string(Parser *p, int *out_off, int *out_len)
{
    KcJsonDoc *d = p->doc;
    size_t start = p->pos;
    size_t begin = d->char_len;
    p->pos++;
    for (;;) {
        unsigned c;
        size_t n;
        if (p->pos >= p->len) {
            return fail(p, start, "unterminated string (no closing '\"' before the end of the input)");
        }
        c = p->s[p->pos];
        if (c == '"') {
            p->pos++;
            break;
        }
        if (c == '\\') {
            if (parse_escape(p, start) != 0) {
                return -1;
            }
            continue;
        }
        if (c < 0x20u) {
            return fail(p, p->pos, "raw control character 0x%02X in a string (write it as an escape such as "
                        "\\n, or is the closing '\"' missing?)", c);
        }
        if (c < 0x80u) {
            if (reserve(p, 1, p->pos) != 0) {
                return -1;
            }
            d->chars[d->char_len++] = (char)c;
            p->pos++;
            continue;
        }
        n = utf8_length(p->s + p->pos, p->len - p->pos);
        if (n == 0) {
            return fail(p, p->pos, "invalid UTF-8 in a string (byte 0x%02X)", c);
        }
        if (reserve(p, n, p->pos) != 0) {
            return -1;
        }
        memcpy(d->chars + d->char_len, p->s + p->pos, n);
        d->char_len += n;
        p->pos += n;
    }
    if (reserve(p, 1, start) != 0) {
        return -1;
    }
    d->chars[d->char_len++] = '\0';
    *out_off = (int)begin;
    *out_len = (int)(d->char_len - begin - 1);
    return 0;
}

/* A number at p->pos. The value is converted without depending on the C locale's decimal point: the
 * digits are rewritten as an integer mantissa with a decimal exponent ("-12.5e3" -> "-125e2") and read
 * by strtod, which is correctly rounded. The source text is kept for messages. */
static int parse_number(Parser *p, int parent, int *out)
{
    KcJsonDoc *d = p->doc;
    const unsigned char *s = p->s;
    size_t start = p->pos;
    size_t i = p->pos;
    size_t j;
    size_t n;
    long frac = 0;
    long expo = 0;
    long esign = 1;
    char *raw;
    char *q;
    char *scratch;
    double value;
    char buf[32];
    if (s[i] == '-') {
        i++;
    }
    if (i >= p->len || !is_digit(s[i])) {
        int word = i < p->len && (s[i] == 'I' || s[i] == 'i' || s[i] == 'N');
        return fail(p, i, "invalid number: expected a digit after '-', got %s%s",
                    describe_at(p, i, buf, sizeof buf), word ? " (JSON has no Infinity or NaN)" : "");
    }
    if (s[i] == '0') {
        i++;
        if (i < p->len && is_digit(s[i])) {
            return fail(p, start, "invalid number: leading zeros are not allowed");
        }
    } else {
        while (i < p->len && is_digit(s[i])) {
            i++;
        }
    }
    if (i < p->len && s[i] == '.') {
        i++;
        if (i >= p->len || !is_digit(s[i])) {
            return fail(p, i, "invalid number: expected a digit after the decimal point, got %s",
                        describe_at(p, i, buf, sizeof buf));
        }
        while (i < p->len && is_digit(s[i])) {
            i++;
        }
    }
    if (i < p->len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < p->len && (s[i] == '+' || s[i] == '-')) {
            i++;
        }
        if (i >= p->len || !is_digit(s[i])) {
            return fail(p, i, "invalid number: expected a digit in the exponent, got %s",
                        describe_at(p, i, buf, sizeof buf));
        }
        while (i < p->len && is_digit(s[i])) {
            i++;
        }
    }
    n = i - start;
    /* the source text with its NUL, then scratch space for the rewritten form */
    if (reserve(p, 2 * n + 40, start) != 0) {
        return -1;
    }
    raw = d->chars + d->char_len;
    memcpy(raw, s + start, n);
    raw[n] = '\0';
    q = raw + n + 1;
    scratch = q;
    j = start;
    if (s[j] == '-') {
        *q++ = '-';
        j++;
    }
    while (j < i && is_digit(s[j])) {
        *q++ = (char)s[j++];
    }
    if (j < i && s[j] == '.') {
        j++;
        while (j < i && is_digit(s[j])) {
            *q++ = (char)s[j++];
            frac++;
        }
    }
    if (j < i) { /* exponent */
        j++;
        if (s[j] == '-') {
            esign = -1;
            j++;
        } else if (s[j] == '+') {
            j++;
        }
        while (j < i) {
            if (expo < KC_JSON_EXP_SATURATION) {
                expo = expo * 10 + (long)(s[j] - '0');
            }
            j++;
        }
    }
    snprintf(q, 32, "e%ld", esign * expo - frac);
    value = strtod(scratch, NULL);
    if (new_node(p, KC_JSON_NUMBER, start, parent, out) != 0) {
        return -1;
    }
    d->nodes[*out].number = value;
    d->nodes[*out].str = (int)d->char_len;
    d->nodes[*out].str_len = (int)n;
    d->char_len += n + 1;
    p->pos = i;
    return 0;
}

/* true, false, null, or an error naming the word found. */
static int parse_word(Parser *p, int parent, int *out)
{
    size_t start = p->pos;
    size_t i = p->pos;
    size_t n;
    const char *w = (const char *)p->s + start;
    const char *hint;
    char shown[64];
    while (i < p->len && is_word_char(p->s[i])) {
        i++;
    }
    n = i - start;
    if (n == 4 && memcmp(w, "true", 4) == 0) {
        if (new_node(p, KC_JSON_BOOL, start, parent, out) != 0) {
            return -1;
        }
        p->doc->nodes[*out].boolean = 1;
    } else if (n == 5 && memcmp(w, "false", 5) == 0) {
        if (new_node(p, KC_JSON_BOOL, start, parent, out) != 0) {
            return -1;
        }
    } else if (n == 4 && memcmp(w, "null", 4) == 0) {
        if (new_node(p, KC_JSON_NULL, start, parent, out) != 0) {
            return -1;
        }
    } else {
        if ((n == 3 && (memcmp(w, "NaN", 3) == 0 || memcmp(w, "nan", 3) == 0 || memcmp(w, "inf", 3) == 0)) ||
            (n == 8 && memcmp(w, "Infinity", 8) == 0)) {
            hint = " (JSON has no NaN or Infinity)";
        } else if ((n == 4 && (memcmp(w, "True", 4) == 0 || memcmp(w, "None", 4) == 0 ||
                               memcmp(w, "NULL", 4) == 0 || memcmp(w, "Null", 4) == 0 ||
                               memcmp(w, "TRUE", 4) == 0)) ||
                   (n == 5 && (memcmp(w, "False", 5) == 0 || memcmp(w, "FALSE", 5) == 0))) {
            hint = " (the JSON literals are true, false and null, in lower case)";
        } else {
            hint = " (expected a value: a string in double quotes, a number, an object, an array, "
                   "true, false or null)";
        }
        kc_json_printable(shown, sizeof shown, w, n, 32);
        return fail(p, start, "invalid literal '%s'%s", shown, hint);
    }
    p->pos = i;
    return 0;
}

static int parse_array(Parser *p, int parent, int depth, int *out)
{
    size_t open = p->pos;
    int self = -1;
    int last = -1;
    int child;
    char buf[32];
    if (depth >= p->max_depth) {
        return fail(p, open, "nesting too deep (more than %d levels of arrays and objects)", p->max_depth);
    }
    if (new_node(p, KC_JSON_ARRAY, open, parent, &self) != 0) {
        return -1;
    }
    p->pos++;
    skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == ']') {
        p->pos++;
        *out = self;
        return 0;
    }
    for (;;) {
        if (parse_value(p, self, depth + 1, &child) != 0) {
            return -1;
        }
        link_child(p->doc, self, &last, child);
        skip_ws(p);
        if (p->pos >= p->len) {
            return fail(p, p->pos, "expected ',' or ']' after an array element, got end of input "
                        "(the array opened at line %d is not closed)", line_of(p, open));
        }
        if (p->s[p->pos] == ']') {
            p->pos++;
            break;
        }
        if (p->s[p->pos] != ',') {
            unsigned c = p->s[p->pos];
            int value_start = c == '"' || c == '[' || c == '{' || c == '-' || is_digit(c);
            return fail(p, p->pos, "expected ',' or ']' after an array element, got %s%s",
                        describe_at(p, p->pos, buf, sizeof buf), value_start ? " (is a ',' missing?)" : "");
        }
        p->pos++;
        skip_ws(p);
        if (p->pos < p->len && p->s[p->pos] == ']') {
            return fail(p, p->pos, "expected a value after ',', got ']' (trailing commas are not allowed)");
        }
    }
    *out = self;
    return 0;
}

static int parse_object(Parser *p, int parent, int depth, int *out)
{
    KcJsonDoc *d = p->doc;
    size_t open = p->pos;
    int self = -1;
    int last = -1;
    char buf[32];
    if (depth >= p->max_depth) {
        return fail(p, open, "nesting too deep (more than %d levels of arrays and objects)", p->max_depth);
    }
    if (new_node(p, KC_JSON_OBJECT, open, parent, &self) != 0) {
        return -1;
    }
    p->pos++;
    skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == '}') {
        p->pos++;
        *out = self;
        return 0;
    }
    for (;;) {
        size_t key_at = p->pos;
        int key_off;
        int key_len;
        int dup;
        int child;
        if (p->pos >= p->len || p->s[p->pos] != '"') {
            int trailing = last >= 0 && p->pos < p->len && p->s[p->pos] == '}';
            return fail(p, p->pos, "expected a member name (a string in double quotes)%s, got %s%s",
                        last >= 0 ? " after ','" : " or '}'", describe_at(p, p->pos, buf, sizeof buf),
                        trailing ? " (trailing commas are not allowed)" : "");
        }
        if (parse_string(p, &key_off, &key_len) != 0) {
            return -1;
        }
        dup = find_member(d, self, d->chars + key_off, (size_t)key_len);
        if (dup >= 0) {
            char shown[96];
            kc_json_printable(shown, sizeof shown, d->chars + key_off, (size_t)key_len, 64);
            return fail(p, key_at, "duplicate member name '%s' in an object (first given at line %d)", shown,
                        line_of(p, (size_t)d->nodes[dup].offset));
        }
        skip_ws(p);
        if (p->pos >= p->len || p->s[p->pos] != ':') {
            return fail(p, p->pos, "expected ':' after the member name, got %s",
                        describe_at(p, p->pos, buf, sizeof buf));
        }
        p->pos++;
        if (parse_value(p, self, depth + 1, &child) != 0) {
            return -1;
        }
        d->nodes[child].key = key_off;
        d->nodes[child].key_len = key_len;
        insert_member(d, child);
        link_child(d, self, &last, child);
        skip_ws(p);
        if (p->pos >= p->len) {
            return fail(p, p->pos, "expected ',' or '}' after an object member, got end of input "
                        "(the object opened at line %d is not closed)", line_of(p, open));
        }
        if (p->s[p->pos] == '}') {
            p->pos++;
            break;
        }
        if (p->s[p->pos] != ',') {
            int quote = p->s[p->pos] == '"';
            return fail(p, p->pos, "expected ',' or '}' after an object member, got %s%s",
                        describe_at(p, p->pos, buf, sizeof buf), quote ? " (is a ',' missing?)" : "");
        }
        p->pos++;
        skip_ws(p);
    }
    *out = self;
    return 0;
}

static int parse_value(Parser *p, int parent, int depth, int *out)
{
    unsigned c;
    char buf[32];
    skip_ws(p);
    if (p->pos >= p->len) {
        return fail(p, p->pos, "expected a value, got end of input");
    }
    c = p->s[p->pos];
    if (c == '{') {
        return parse_object(p, parent, depth, out);
    }
    if (c == '[') {
        return parse_array(p, parent, depth, out);
    }
    if (c == '"') {
        size_t at = p->pos;
        int off;
        int len;
        if (parse_string(p, &off, &len) != 0 || new_node(p, KC_JSON_STRING, at, parent, out) != 0) {
            return -1;
        }
        p->doc->nodes[*out].str = off;
        p->doc->nodes[*out].str_len = len;
        return 0;
    }
    if (c == '-' || is_digit(c)) {
        return parse_number(p, parent, out);
    }
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
        return parse_word(p, parent, out);
    }
    if (c == '/') {
        return fail(p, p->pos, "expected a value, got '/' (JSON does not allow comments)");
    }
    if (c == '\'') {
        return fail(p, p->pos, "expected a value, got \"'\" (JSON strings use double quotes)");
    }
    if (c == '+' || c == '.') {
        return fail(p, p->pos, "expected a value, got '%c' (a JSON number starts with '-' or a digit)", (char)c);
    }
    return fail(p, p->pos, "expected a value, got %s", describe_at(p, p->pos, buf, sizeof buf));
}

size_t kc_json_nodes_bound(size_t len)
{
    /* A valid text of len bytes holds at most (len + 1) / 2 values; a truncated one may also have
     * up to KC_JSON_DEPTH_LIMIT unclosed containers. */
    return (len / 2) + 1 + KC_JSON_DEPTH_LIMIT + 1;
}

size_t kc_json_chars_bound(size_t len)
{
    /* decoded strings are shorter than their source; numbers keep their text and need scratch */
    return 3 * len + 64;
}

int kc_json_parse(KcJsonDoc *doc, KcJsonNode *nodes, size_t node_cap, char *chars, size_t char_cap,
                  const char *text, size_t len, int max_depth, KcJsonError *err)
{
    Parser p;
    int root;
    size_t i;
    size_t nb;
    char buf[32];
    if (err != NULL) {
        err->offset = 0;
        err->line = 1;
        err->column = 1;
        err->message[0] = '\0';
    }
    if (doc == NULL) {
        if (err != NULL) {
            snprintf(err->message, sizeof err->message, "no document to parse into");
        }
        return -1;
    }
    doc->nodes = nodes;
    doc->node_cap = node_cap > (size_t)INT_MAX ? (size_t)INT_MAX : node_cap;
    doc->node_count = 0;
    doc->chars = chars;
    doc->char_cap = char_cap > (size_t)INT_MAX ? (size_t)INT_MAX : char_cap;
    doc->char_len = 0;
    doc->n_buckets = 0;
    doc->text = text;
    doc->text_len = len;
    p.doc = doc;
    p.s = (const unsigned char *)text;
    p.len = text != NULL ? len : 0;
    p.pos = 0;
    p.err = err;
    p.max_depth = max_depth <= 0 ? KC_JSON_DEFAULT_MAX_DEPTH
                                 : (max_depth > KC_JSON_DEPTH_LIMIT ? KC_JSON_DEPTH_LIMIT : max_depth);
    if (len > KC_JSON_MAX_TEXT) {
        fail(&p, 0, "text too long (%lu bytes)", (unsigned long)len);
        goto failed;
    }
    if (nodes == NULL || doc->node_cap == 0 || chars == NULL || doc->char_cap == 0) {
        fail(&p, 0, "no pool to parse into");
        goto failed;
    }
    nb = kc_json_nodes_bound(p.len);
    if (nb > doc->node_cap) {
        nb = doc->node_cap;
    }
    for (i = 0; i < nb; i++) {
        nodes[i].hash_head = -1;
    }
    doc->n_buckets = nb;
    if (p.len >= 3 && p.s[0] == 0xEFu && p.s[1] == 0xBBu && p.s[2] == 0xBFu) {
        p.pos = 3; /* UTF-8 byte order mark */
    }
    skip_ws(&p);
    if (p.pos >= p.len) {
        fail(&p, p.pos, "no JSON value (the text is empty or only white space)");
        goto failed;
    }
    if (parse_value(&p, -1, 0, &root) != 0) {
        goto failed;
    }
    skip_ws(&p);
    if (p.pos < p.len) {
        fail(&p, p.pos, "unexpected %s after the JSON value (a JSON text holds one value)",
             describe_at(&p, p.pos, buf, sizeof buf));
        goto failed;
    }
    return 0;
failed:
    doc->node_count = 0;
    if (err != NULL) {
        kc_json_position(text, p.len, err->offset, &err->line, &err->column);
    }
    return -1;
}

static const KcJsonNode *node_at(const KcJsonDoc *doc, int index)
{
    if (index < 0 || (size_t)index >= doc->node_count) {
        return NULL;
    }
    return &doc->nodes[index];
}

const KcJsonNode *kc_json_root(const KcJsonDoc *doc)
{
    if (doc == NULL || doc->node_count == 0) {
        return NULL;
    }
    return &doc->nodes[0];
}

const KcJsonNode *kc_json_getn(const KcJsonDoc *doc, const KcJsonNode *obj, const char *name, size_t len)
{
    if (doc == NULL || obj == NULL || obj->type != KC_JSON_OBJECT || doc->node_count == 0) {
        return NULL;
    }
    if (name == NULL) {
        if (len > 0) {
            return NULL;
        }
        name = "";
    }
    return node_at(doc, find_member(doc, (int)(obj - doc->nodes), name, len));
}

const KcJsonNode *kc_json_get(const KcJsonDoc *doc, const KcJsonNode *obj, const char *name)
{
    return kc_json_getn(doc, obj, name, name != NULL ? strlen(name) : 0);
}

const KcJsonNode *kc_json_first(const KcJsonDoc *doc, const KcJsonNode *container)
{
    if (doc == NULL || container == NULL ||
        (container->type != KC_JSON_ARRAY && container->type != KC_JSON_OBJECT)) {
        return NULL;
    }
    return node_at(doc, container->first);
}

const KcJsonNode *kc_json_next(const KcJsonDoc *doc, const KcJsonNode *node)
{
    if (doc == NULL || node == NULL) {
        return NULL;
    }
    return node_at(doc, node->next);
}

const KcJsonNode *kc_json_at(const KcJsonDoc *doc, const KcJsonNode *container, size_t index)
{
    const KcJsonNode *n;
    if (container == NULL || index >= kc_json_count(container)) {
        return NULL;
    }
    n = kc_json_first(doc, container);
    while (n != NULL && index > 0) {
        n = kc_json_next(doc, n);
        index--;
    }
    return n;
}

size_t kc_json_count(const KcJsonNode *node)
{
    if (node == NULL || (node->type != KC_JSON_ARRAY && node->type != KC_JSON_OBJECT)) {
        return 0;
    }
    return (size_t)node->count;
}

int kc_json_number(const KcJsonNode *node, double *out)
{
    if (node == NULL || node->type != KC_JSON_NUMBER) {
        return -1;
    }
    if (out != NULL) {
        *out = node->number;
    }
    return 0;
}

static const char *chars_at(const KcJsonDoc *doc, int off, int n, size_t *len)
{
    if (len != NULL) {
        *len = (size_t)n;
    }
    return doc->chars + off;
}

const char *kc_json_string(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len)
{
    if (doc == NULL || node == NULL || node->type != KC_JSON_STRING) {
        return NULL;
    }
    return chars_at(doc, node->str, node->str_len, len);
}

const char *kc_json_number_text(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len)
{
    if (doc == NULL || node == NULL || node->type != KC_JSON_NUMBER) {
        return NULL;
    }
    return chars_at(doc, node->str, node->str_len, len);
}

const char *kc_json_key(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len)
{
    if (doc == NULL || node == NULL || node->key < 0) {
        return NULL;
    }
    return chars_at(doc, node->key, node->key_len, len);
}

const char *kc_json_type_name(KcJsonType type)
{
    switch (type) {
    case KC_JSON_NULL: return "null";
    case KC_JSON_BOOL: return "a boolean";
    case KC_JSON_NUMBER: return "a number";
    case KC_JSON_STRING: return "a string";
    case KC_JSON_ARRAY: return "an array";
    case KC_JSON_OBJECT: return "an object";
    }
    return "an unknown value";
}

void kc_json_position(const char *text, size_t len, size_t offset, int *line, int *column)
{
    const unsigned char *s = (const unsigned char *)text;
    size_t i = 0;
    long l = 1;
    long c = 1;
    if (text == NULL) {
        offset = 0;
    }
    if (offset > len) {
        offset = len;
    }
    if (offset >= 3 && s[0] == 0xEFu && s[1] == 0xBBu && s[2] == 0xBFu) {
        i = 3;
    }
    for (; i < offset; i++) {
        if (s[i] == '\n') {
            l++;
            c = 1;
        } else if (s[i] == '\r') {
            if (i + 1 < len && s[i + 1] == '\n') {
                continue;
            }
            l++;
            c = 1;
        } else if ((s[i] & 0xC0u) != 0x80u && c < INT_MAX) {
            c++;
        }
    }
    if (line != NULL) {
        *line = l > INT_MAX ? INT_MAX : (int)l;
    }
    if (column != NULL) {
        *column = (int)c;
    }
}

void kc_json_printable(char *dst, size_t dstlen, const char *src, size_t srclen, size_t max_bytes)
{
    const unsigned char *s = (const unsigned char *)src;
    size_t lim = srclen;
    size_t o = 0;
    size_t i = 0;
    int cut = 0;
    if (dst == NULL || dstlen == 0) {
        return;
    }
    if (src == NULL) {
        lim = 0;
    }
    if (lim > max_bytes) {
        lim = max_bytes;
        cut = 1;
    }
    while (i < lim) {
        char esc[8];
        const char *piece = esc;
        size_t n = 1;
        unsigned c = s[i];
        size_t step = 1;
        if (c == '\n') {
            piece = "\\n";
            n = 2;
        } else if (c == '\t') {
            piece = "\\t";
            n = 2;
        } else if (c == '\r') {
            piece = "\\r";
            n = 2;
        } else if (c == '\\') {
            piece = "\\\\";
            n = 2;
        } else if (c == '\'') {
            piece = "\\'";
            n = 2;
        } else if (c < 0x20u || c == 0x7Fu) {
            snprintf(esc, sizeof esc, "\\x%02X", c);
            n = 4;
        } else if (c >= 0x80u) {
            size_t u = utf8_length(s + i, srclen - i);
            if (u == 0) {
                snprintf(esc, sizeof esc, "\\x%02X", c);
                n = 4;
            } else {
                if (i + u > lim) {
                    cut = 1;
                    break;
                }
                piece = src + i;
                n = u;
                step = u;
            }
        } else {
            esc[0] = (char)c;
        }
        if (o + n + 4 > dstlen) { /* keep room for "..." and the NUL */
            cut = 1;
            break;
        }
        memcpy(dst + o, piece, n);
        o += n;
        i += step;
    }
    if (cut && o + 4 <= dstlen) {
        memcpy(dst + o, "...", 3);
        o += 3;
    }
    dst[o] = '\0';
}
