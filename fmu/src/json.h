/*
 * json.h -- a small strict JSON parser (RFC 8259) into a caller-provided pool.
 *
 * The parser allocates nothing. The caller provides a node array and a character array (they may be
 * heap-allocated); kc_json_nodes_bound() and kc_json_chars_bound() give sizes that are always enough
 * for a text of a given length. Parsed strings are decoded (escapes, \uXXXX -> UTF-8) into the
 * character array and NUL-terminated; they may also contain NUL bytes (from \u0000), so use the
 * returned lengths.
 *
 * Strictness: objects, arrays, strings, numbers, true, false and null as in RFC 8259; no comments,
 * trailing commas, single quotes, leading zeros, NaN or Infinity; the text must be valid UTF-8 with
 * no raw control characters in strings and no unpaired surrogates; exactly one value at the top level
 * (any type). A leading UTF-8 byte order mark is ignored (RFC 8259 section 8.1 allows that). Duplicate
 * member names within one object are an error (names compare after decoding escapes). Nesting of
 * arrays and objects is limited to max_depth levels.
 *
 * Numbers are converted independently of the C locale (correctly rounded by strtod). A number beyond
 * the double range becomes +-HUGE_VAL (infinity); callers that need finite values check isfinite().
 *
 * Syntax errors carry the byte offset, 1-based line and column (in characters) and a one-line message.
 */
#ifndef KC_JSON_H
#define KC_JSON_H

#include <stddef.h>

#define KC_JSON_DEFAULT_MAX_DEPTH 64
#define KC_JSON_DEPTH_LIMIT 512 /* larger max_depth values are clamped to this */

typedef enum KcJsonType {
    KC_JSON_NULL = 0,
    KC_JSON_BOOL = 1,
    KC_JSON_NUMBER = 2,
    KC_JSON_STRING = 3,
    KC_JSON_ARRAY = 4,
    KC_JSON_OBJECT = 5
} KcJsonType;

/* One value of the document. Read it through the functions below; the int fields are indices into
 * the pool or offsets into the character array (-1 when unused). */
typedef struct KcJsonNode {
    double number;    /* KC_JSON_NUMBER */
    KcJsonType type;
    int boolean;      /* KC_JSON_BOOL: 0 or 1 */
    int str;          /* STRING: decoded value; NUMBER: the number's source text */
    int str_len;
    int key;          /* member of an object: its decoded name */
    int key_len;
    int offset;       /* byte offset of the value in the text */
    int parent;       /* containing array/object, -1 for the root */
    int first;        /* ARRAY/OBJECT: first element/member */
    int next;         /* next element/member of the parent */
    int count;        /* ARRAY/OBJECT: number of elements/members */
    int hash_next;    /* internal: next member in the same hash chain */
    int hash_head;    /* internal: head of the hash chain whose number is this node's index */
} KcJsonNode;

typedef struct KcJsonDoc {
    KcJsonNode *nodes;
    size_t node_cap;
    size_t node_count; /* 0 after a failed parse */
    char *chars;
    size_t char_cap;
    size_t char_len;
    size_t n_buckets;  /* internal: number of hash chains (<= node_cap) */
    const char *text;  /* the parsed text (not copied) */
    size_t text_len;
} KcJsonDoc;

typedef struct KcJsonError {
    size_t offset;     /* byte offset of the error in the text */
    int line;          /* 1-based */
    int column;        /* 1-based, in characters (UTF-8 sequences count as one) */
    char message[256]; /* one line, without the position */
} KcJsonError;

/* Pool sizes that are always enough for a text of len bytes. */
size_t kc_json_nodes_bound(size_t len);
size_t kc_json_chars_bound(size_t len);

/* Parses text[0..len) into the pool. max_depth <= 0 selects KC_JSON_DEFAULT_MAX_DEPTH.
 * Returns 0 on success, -1 on a syntax error or a pool that is too small (err filled when not NULL).
 * The text must stay alive while the document is used. */
int kc_json_parse(KcJsonDoc *doc, KcJsonNode *nodes, size_t node_cap, char *chars, size_t char_cap,
                  const char *text, size_t len, int max_depth, KcJsonError *err);

/* The top-level value, NULL if the document was not parsed successfully. */
const KcJsonNode *kc_json_root(const KcJsonDoc *doc);

/* Member of an object by name (exact bytes), NULL if absent or obj is not an object. O(1) on average. */
const KcJsonNode *kc_json_get(const KcJsonDoc *doc, const KcJsonNode *obj, const char *name);
const KcJsonNode *kc_json_getn(const KcJsonDoc *doc, const KcJsonNode *obj, const char *name, size_t len);

/* Element index of an array (or member index of an object), NULL if out of range or not a container. */
const KcJsonNode *kc_json_at(const KcJsonDoc *doc, const KcJsonNode *container, size_t index);

/* Iteration: first element/member of a container, next sibling; NULL at the end. */
const KcJsonNode *kc_json_first(const KcJsonDoc *doc, const KcJsonNode *container);
const KcJsonNode *kc_json_next(const KcJsonDoc *doc, const KcJsonNode *node);

/* Number of elements/members of a container, 0 for other values. */
size_t kc_json_count(const KcJsonNode *node);

/* 0 and *out = value if node is a number, -1 otherwise. */
int kc_json_number(const KcJsonNode *node, double *out);

/* Decoded string (NUL-terminated, *len bytes without the NUL; len may be NULL), NULL if not a string. */
const char *kc_json_string(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len);

/* The source text of a number as written in the file (e.g. "28.0", "1e999"), NULL if not a number. */
const char *kc_json_number_text(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len);

/* Name of an object member, NULL if node is not a member of an object. */
const char *kc_json_key(const KcJsonDoc *doc, const KcJsonNode *node, size_t *len);

/* "null", "a boolean", "a number", "a string", "an array", "an object". */
const char *kc_json_type_name(KcJsonType type);

/* 1-based line and column (in characters) of a byte offset in text. */
void kc_json_position(const char *text, size_t len, size_t offset, int *line, int *column);

/* Copies src[0..srclen) into dst for use in a one-line message: control characters, backslash and quote are
 * escaped (\n, \t, \', \xNN), other bytes (valid UTF-8) kept. At most max_bytes source bytes are shown,
 * cut on a character boundary and followed by "..." when cut (also when dst is too small).
 * dst is always NUL-terminated (when dstlen > 0). */
void kc_json_printable(char *dst, size_t dstlen, const char *src, size_t srclen, size_t max_bytes);

#endif
