/* test_json.c -- tests of fmu/src/json.c. Prints "N passed, N failed"; exits non-zero on failure. */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"

typedef struct T {
    int passed;
    int failed;
} T;

static void check(T *t, int ok, const char *what, int line)
{
    if (ok) {
        t->passed++;
    } else {
        t->failed++;
        printf("FAIL test_json.c:%d: %s\n", line, what);
    }
}

#define CHECK(t, cond) check((t), (cond) != 0, #cond, __LINE__)

/* A parse with a pool of the documented bound size. */
typedef struct Parsed {
    KcJsonDoc doc;
    KcJsonNode *nodes;
    char *chars;
    KcJsonError err;
    int rc;
} Parsed;

static int parse(Parsed *p, const char *text, size_t len, int max_depth)
{
    size_t nn = kc_json_nodes_bound(len);
    size_t nc = kc_json_chars_bound(len);
    p->nodes = (KcJsonNode *)malloc(nn * sizeof *p->nodes);
    p->chars = (char *)malloc(nc);
    if (p->nodes == NULL || p->chars == NULL) {
        printf("out of memory\n");
        exit(2);
    }
    p->rc = kc_json_parse(&p->doc, p->nodes, nn, p->chars, nc, text, len, max_depth, &p->err);
    return p->rc;
}

static void done(Parsed *p)
{
    free(p->nodes);
    free(p->chars);
    p->nodes = NULL;
    p->chars = NULL;
}

static int parse_str(Parsed *p, const char *text)
{
    return parse(p, text, strlen(text), 0);
}

static int str_is(const KcJsonDoc *d, const KcJsonNode *n, const char *expect, size_t expect_len)
{
    size_t len;
    const char *s = kc_json_string(d, n, &len);
    return s != NULL && len == expect_len && memcmp(s, expect, len) == 0 && s[len] == '\0';
}

static double num(const KcJsonNode *n)
{
    double v = -12345.678;
    if (kc_json_number(n, &v) != 0) {
        return -12345.678;
    }
    return v;
}

static void test_document(T *t)
{
    Parsed p;
    const char *text = "{\"a\": 1, \"b\": [true, false, null], \"c\": {\"d\": \"x\"}, \"e\": -0.5e-3,\n"
                       " \"f\": [], \"g\": {}, \"\": 0}";
    const KcJsonNode *root;
    const KcJsonNode *b;
    const KcJsonNode *m;
    size_t len;
    const char *k;
    CHECK(t, parse_str(&p, text) == 0);
    root = kc_json_root(&p.doc);
    CHECK(t, root != NULL && root->type == KC_JSON_OBJECT);
    CHECK(t, kc_json_count(root) == 7);
    CHECK(t, num(kc_json_get(&p.doc, root, "a")) == 1.0);
    b = kc_json_get(&p.doc, root, "b");
    CHECK(t, b != NULL && b->type == KC_JSON_ARRAY && kc_json_count(b) == 3);
    CHECK(t, kc_json_at(&p.doc, b, 0)->type == KC_JSON_BOOL && kc_json_at(&p.doc, b, 0)->boolean == 1);
    CHECK(t, kc_json_at(&p.doc, b, 1)->type == KC_JSON_BOOL && kc_json_at(&p.doc, b, 1)->boolean == 0);
    CHECK(t, kc_json_at(&p.doc, b, 2)->type == KC_JSON_NULL);
    CHECK(t, kc_json_at(&p.doc, b, 3) == NULL);
    CHECK(t, kc_json_key(&p.doc, kc_json_at(&p.doc, b, 0), NULL) == NULL); /* array elements have no name */
    CHECK(t, str_is(&p.doc, kc_json_get(&p.doc, kc_json_get(&p.doc, root, "c"), "d"), "x", 1));
    CHECK(t, num(kc_json_get(&p.doc, root, "e")) == -0.5e-3);
    k = kc_json_number_text(&p.doc, kc_json_get(&p.doc, root, "e"), &len);
    CHECK(t, k != NULL && len == 7 && strcmp(k, "-0.5e-3") == 0);
    CHECK(t, kc_json_count(kc_json_get(&p.doc, root, "f")) == 0);
    CHECK(t, kc_json_first(&p.doc, kc_json_get(&p.doc, root, "f")) == NULL);
    CHECK(t, kc_json_get(&p.doc, root, "g")->type == KC_JSON_OBJECT);
    CHECK(t, num(kc_json_get(&p.doc, root, "")) == 0.0);
    CHECK(t, kc_json_get(&p.doc, root, "zz") == NULL);
    CHECK(t, kc_json_get(&p.doc, root, "A") == NULL);
    CHECK(t, kc_json_getn(&p.doc, root, "ab", 1) != NULL); /* "a" by length */
    CHECK(t, kc_json_get(&p.doc, b, "a") == NULL);     /* not an object */
    CHECK(t, kc_json_get(&p.doc, kc_json_get(&p.doc, root, "c"), "a") == NULL); /* other object */
    /* members in file order, with their names */
    m = kc_json_first(&p.doc, root);
    k = kc_json_key(&p.doc, m, &len);
    CHECK(t, k != NULL && len == 1 && k[0] == 'a');
    m = kc_json_next(&p.doc, m);
    k = kc_json_key(&p.doc, m, &len);
    CHECK(t, k != NULL && len == 1 && k[0] == 'b');
    CHECK(t, kc_json_at(&p.doc, root, 6) != NULL && kc_json_key(&p.doc, kc_json_at(&p.doc, root, 6), &len) != NULL &&
                 len == 0);
    /* type checks of the accessors */
    CHECK(t, kc_json_number(b, NULL) == -1);
    CHECK(t, kc_json_string(&p.doc, b, NULL) == NULL);
    CHECK(t, kc_json_number_text(&p.doc, b, NULL) == NULL);
    CHECK(t, kc_json_count(kc_json_get(&p.doc, root, "a")) == 0);
    CHECK(t, kc_json_first(&p.doc, kc_json_get(&p.doc, root, "a")) == NULL);
    done(&p);
}

static void test_scalars_and_null_arguments(T *t)
{
    Parsed p;
    KcJsonDoc doc;
    KcJsonError err;
    KcJsonNode nodes[4];
    char chars[64];
    CHECK(t, parse_str(&p, " 42 ") == 0 && num(kc_json_root(&p.doc)) == 42.0);
    done(&p);
    CHECK(t, parse_str(&p, "\"s\"") == 0 && str_is(&p.doc, kc_json_root(&p.doc), "s", 1));
    done(&p);
    CHECK(t, parse_str(&p, "true") == 0 && kc_json_root(&p.doc)->type == KC_JSON_BOOL);
    done(&p);
    CHECK(t, parse_str(&p, "\t\r\nnull\n") == 0 && kc_json_root(&p.doc)->type == KC_JSON_NULL);
    done(&p);
    CHECK(t, parse_str(&p, "\xEF\xBB\xBF{}") == 0 && kc_json_root(&p.doc)->type == KC_JSON_OBJECT); /* BOM */
    done(&p);
    /* NULL arguments never crash */
    CHECK(t, kc_json_parse(NULL, nodes, 4, chars, 64, "1", 1, 0, &err) == -1);
    CHECK(t, kc_json_parse(&doc, NULL, 4, chars, 64, "1", 1, 0, &err) == -1 && kc_json_root(&doc) == NULL);
    CHECK(t, kc_json_parse(&doc, nodes, 4, NULL, 64, "1", 1, 0, NULL) == -1);
    CHECK(t, kc_json_parse(&doc, nodes, 4, chars, 64, NULL, 0, 0, &err) == -1);
    CHECK(t, kc_json_parse(&doc, nodes, 4, chars, 64, "[1]", 3, 0, NULL) == 0);
    CHECK(t, kc_json_root(NULL) == NULL);
    CHECK(t, kc_json_get(NULL, kc_json_root(&doc), "a") == NULL);
    CHECK(t, kc_json_get(&doc, NULL, "a") == NULL);
    CHECK(t, kc_json_at(&doc, NULL, 0) == NULL);
    CHECK(t, kc_json_next(&doc, NULL) == NULL);
    CHECK(t, kc_json_count(NULL) == 0);
    CHECK(t, kc_json_number(NULL, NULL) == -1);
    CHECK(t, kc_json_string(NULL, NULL, NULL) == NULL);
    CHECK(t, kc_json_key(&doc, NULL, NULL) == NULL);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_OBJECT), "an object") == 0);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_ARRAY), "an array") == 0);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_STRING), "a string") == 0);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_NUMBER), "a number") == 0);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_BOOL), "a boolean") == 0);
    CHECK(t, strcmp(kc_json_type_name(KC_JSON_NULL), "null") == 0);
}

typedef struct NumberCase {
    const char *text;
    double value;
} NumberCase;

static void test_numbers(T *t)
{
    static const NumberCase cases[] = {
        {"0", 0.0},
        {"1", 1.0},
        {"-1", -1.0},
        {"1.5", 1.5},
        {"0.1", 0.1},
        {"-0.5", -0.5},
        {"1e3", 1000.0},
        {"1E+3", 1000.0},
        {"1e-3", 1e-3},
        {"12.5e-1", 1.25},
        {"123456789012345678901234567890", 123456789012345678901234567890.0},
        {"0.1000000000000000055511151231257827021181583404541015625", 0.1},
        {"0.30000000000000004", 0.30000000000000004},
        {"2.2250738585072014e-308", 2.2250738585072014e-308},
        {"4.9e-324", 4.9e-324},
        {"1.7976931348623157e308", 1.7976931348623157e308},
        {"1e-400", 0.0},
        {"0e99999999999999999999", 0.0},
        {"0.000000000000000000000000000000000000001e39", 1.0},
        {"100000000000000000000000000000000000000e-37", 10.0},
    };
    size_t i;
    Parsed p;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int ok = parse_str(&p, cases[i].text) == 0 && num(kc_json_root(&p.doc)) == cases[i].value;
        if (!ok) {
            printf("  number '%s': rc %d, value %.17g, expected %.17g (%s)\n", cases[i].text, p.rc,
                   p.rc == 0 ? num(kc_json_root(&p.doc)) : 0.0, cases[i].value, p.err.message);
        }
        CHECK(t, ok);
        done(&p);
    }
    CHECK(t, parse_str(&p, "-0") == 0 && num(kc_json_root(&p.doc)) == 0.0 && signbit(num(kc_json_root(&p.doc))));
    done(&p);
    CHECK(t, parse_str(&p, "1e400") == 0 && isinf(num(kc_json_root(&p.doc))) && num(kc_json_root(&p.doc)) > 0);
    done(&p);
    CHECK(t, parse_str(&p, "-1e400") == 0 && isinf(num(kc_json_root(&p.doc))) && num(kc_json_root(&p.doc)) < 0);
    done(&p);
    CHECK(t, parse_str(&p, "1e99999999999999999999999") == 0 && isinf(num(kc_json_root(&p.doc))));
    done(&p);
    CHECK(t, parse_str(&p, "[1,-2.5,3e1]") == 0 && num(kc_json_at(&p.doc, kc_json_root(&p.doc), 1)) == -2.5 &&
                 num(kc_json_at(&p.doc, kc_json_root(&p.doc), 2)) == 30.0);
    done(&p);
}

/* Numbers do not depend on the C locale's decimal point (e.g. ',' in de_DE). */
static void test_locale(T *t)
{
    static const char *const names[] = {"de_DE.UTF-8", "de_DE.utf8", "de_DE", "fr_FR.UTF-8", "fr_FR.utf8",
                                        "nl_NL.UTF-8", "German_Germany.1252"};
    size_t i;
    Parsed p;
    const char *set = NULL;
    for (i = 0; i < sizeof names / sizeof names[0] && set == NULL; i++) {
        set = setlocale(LC_NUMERIC, names[i]);
    }
    if (set == NULL) {
        printf("note: no locale with a ',' decimal point is installed; locale check ran in the C locale\n");
    }
    CHECK(t, parse_str(&p, "[1.5, 2.25e1]") == 0 && num(kc_json_at(&p.doc, kc_json_root(&p.doc), 0)) == 1.5 &&
                 num(kc_json_at(&p.doc, kc_json_root(&p.doc), 1)) == 22.5);
    done(&p);
    setlocale(LC_NUMERIC, "C");
}

static void test_strings(T *t)
{
    Parsed p;
    const KcJsonNode *root;
    CHECK(t, parse_str(&p, "\"\\\"\\\\\\/\\b\\f\\n\\r\\t\"") == 0 &&
                 str_is(&p.doc, kc_json_root(&p.doc), "\"\\/\b\f\n\r\t", 8));
    done(&p);
    CHECK(t, parse_str(&p, "\"\\u00e9\\u20AC\\u0041\"") == 0 &&
                 str_is(&p.doc, kc_json_root(&p.doc), "\xC3\xA9\xE2\x82\xAC" "A", 6));
    done(&p);
    CHECK(t, parse_str(&p, "\"\\ud83d\\ude00\"") == 0 && str_is(&p.doc, kc_json_root(&p.doc), "\xF0\x9F\x98\x80", 4));
    done(&p);
    CHECK(t, parse_str(&p, "\"\\uDBFF\\uDFFF\"") == 0 && str_is(&p.doc, kc_json_root(&p.doc), "\xF4\x8F\xBF\xBF", 4));
    done(&p);
    CHECK(t, parse_str(&p, "\"a\\u0000b\"") == 0 && str_is(&p.doc, kc_json_root(&p.doc), "a\0b", 3));
    done(&p);
    /* raw UTF-8 passes through unchanged */
    CHECK(t, parse_str(&p, "\"\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\x7F\"") == 0 &&
                 str_is(&p.doc, kc_json_root(&p.doc), "\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\x7F", 10));
    done(&p);
    CHECK(t, parse_str(&p, "\"\"") == 0 && str_is(&p.doc, kc_json_root(&p.doc), "", 0));
    done(&p);
    /* member names are decoded before lookup and duplicate checks */
    CHECK(t, parse_str(&p, "{\"a\\u0062\": 1, \"\\u00e9\": 2}") == 0);
    root = kc_json_root(&p.doc);
    CHECK(t, num(kc_json_get(&p.doc, root, "ab")) == 1.0);
    CHECK(t, num(kc_json_get(&p.doc, root, "\xC3\xA9")) == 2.0);
    done(&p);
    /* a NUL inside a member name */
    CHECK(t, parse_str(&p, "{\"a\\u0000\": 1, \"a\": 2}") == 0);
    CHECK(t, num(kc_json_getn(&p.doc, kc_json_root(&p.doc), "a\0", 2)) == 1.0);
    CHECK(t, num(kc_json_get(&p.doc, kc_json_root(&p.doc), "a")) == 2.0);
    done(&p);
    /* the same name in different objects is fine */
    CHECK(t, parse_str(&p, "{\"a\": {\"x\": 1}, \"b\": {\"x\": 2}, \"x\": 3}") == 0);
    root = kc_json_root(&p.doc);
    CHECK(t, num(kc_json_get(&p.doc, kc_json_get(&p.doc, root, "b"), "x")) == 2.0);
    CHECK(t, num(kc_json_get(&p.doc, root, "x")) == 3.0);
    done(&p);
}

typedef struct BadCase {
    const char *text;
    size_t len;
    int line;
    int column;
    const char *contains;
} BadCase;

#define TXT(s) s, sizeof(s) - 1

static void test_malformed(T *t)
{
    static const BadCase cases[] = {
        {TXT(""), 1, 1, "no JSON value"},
        {TXT("   "), 1, 4, "no JSON value"},
        {TXT("[1,]"), 1, 4, "trailing commas are not allowed"},
        {TXT("{\"a\":1,}"), 1, 8, "trailing commas are not allowed"},
        {TXT("{\"a\" 1}"), 1, 6, "expected ':' after the member name, got '1'"},
        {TXT("{a:1}"), 1, 2, "expected a member name (a string in double quotes) or '}', got 'a'"},
        {TXT("{'a':1}"), 1, 2, "expected a member name"},
        {TXT("['a']"), 1, 2, "JSON strings use double quotes"},
        {TXT("01"), 1, 1, "leading zeros are not allowed"},
        {TXT("-01"), 1, 1, "leading zeros are not allowed"},
        {TXT("1."), 1, 3, "expected a digit after the decimal point, got end of input"},
        {TXT("1.e5"), 1, 3, "expected a digit after the decimal point, got 'e'"},
        {TXT(".5"), 1, 1, "a JSON number starts with '-' or a digit"},
        {TXT("+1"), 1, 1, "a JSON number starts with '-' or a digit"},
        {TXT("-"), 1, 2, "expected a digit after '-'"},
        {TXT("1e"), 1, 3, "expected a digit in the exponent"},
        {TXT("1e+"), 1, 4, "expected a digit in the exponent"},
        {TXT("0x10"), 1, 2, "unexpected 'x' after the JSON value"},
        {TXT("NaN"), 1, 1, "invalid literal 'NaN' (JSON has no NaN or Infinity)"},
        {TXT("[Infinity]"), 1, 2, "invalid literal 'Infinity' (JSON has no NaN or Infinity)"},
        {TXT("-Infinity"), 1, 2, "JSON has no Infinity or NaN"},
        {TXT("tru"), 1, 1, "invalid literal 'tru'"},
        {TXT("nulll"), 1, 1, "invalid literal 'nulll'"},
        {TXT("True"), 1, 1, "in lower case"},
        {TXT("\"abc"), 1, 1, "unterminated string"},
        {TXT("\"abc\\"), 1, 1, "unterminated string"},
        {TXT("[\"a\nb\"]"), 1, 4, "raw control character 0x0A in a string"},
        {TXT("\"a\tb\""), 1, 3, "raw control character 0x09"},
        {TXT("\"\\x\""), 1, 2, "invalid escape: '\\' followed by 'x'"},
        {TXT("\"\\u12\""), 1, 2, "expected 4 hex digits"},
        {TXT("\"\\u12G4\""), 1, 2, "expected 4 hex digits"},
        {TXT("\"\\ud800\""), 1, 2, "unpaired UTF-16 surrogate \\uD800"},
        {TXT("\"\\udc00\""), 1, 2, "unpaired UTF-16 surrogate \\uDC00"},
        {TXT("\"\\ud800\\u0041\""), 1, 2, "unpaired UTF-16 surrogate"},
        {TXT("\"\\ud800\\ud800\""), 1, 2, "unpaired UTF-16 surrogate"},
        {TXT("\"\xFF\""), 1, 2, "invalid UTF-8 in a string (byte 0xFF)"},
        {TXT("\"\xC0\xAF\""), 1, 2, "invalid UTF-8"},          /* overlong '/' */
        {TXT("\"\xE0\x80\xAF\""), 1, 2, "invalid UTF-8"},      /* overlong */
        {TXT("\"\xED\xA0\x80\""), 1, 2, "invalid UTF-8"},      /* encoded surrogate */
        {TXT("\"\xF4\x90\x80\x80\""), 1, 2, "invalid UTF-8"},  /* above U+10FFFF */
        {TXT("\"\xE2\x82\""), 1, 2, "invalid UTF-8"},          /* truncated */
        {TXT("\"\x80\""), 1, 2, "invalid UTF-8"},              /* lone continuation byte */
        {TXT("\xFF"), 1, 1, "expected a value, got byte 0xFF"},
        {TXT("\xE2\x80\x9C" "a\xE2\x80\x9D"), 1, 1, "expected a value, got U+201C"},
        {TXT("\0"), 1, 1, "expected a value, got byte 0x00"},
        {TXT("[1]\0"), 1, 4, "unexpected byte 0x00 after the JSON value"},
        {TXT("{} x"), 1, 4, "unexpected 'x' after the JSON value"},
        {TXT("1 2"), 1, 3, "unexpected '2' after the JSON value"},
        {TXT("[1 2]"), 1, 4, "expected ',' or ']' after an array element, got '2' (is a ',' missing?)"},
        {TXT("[1"), 1, 3, "the array opened at line 1 is not closed"},
        {TXT("{\"a\":1"), 1, 7, "the object opened at line 1 is not closed"},
        {TXT("{\"a\":1 \"b\":2}"), 1, 8, "(is a ',' missing?)"},
        {TXT("{"), 1, 2, "expected a member name"},
        {TXT("["), 1, 2, "expected a value, got end of input"},
        {TXT("]"), 1, 1, "expected a value, got ']'"},
        {TXT("// c\n1"), 1, 1, "JSON does not allow comments"},
        {TXT("/* c */ 1"), 1, 1, "JSON does not allow comments"},
        {TXT("{\"a\":1,\"a\":2}"), 1, 8, "duplicate member name 'a' in an object (first given at line 1)"},
        {TXT("{\"a\":1,\n\"\\u0061\":2}"), 2, 1, "duplicate member name 'a'"},
        {TXT("[1,,2]"), 1, 4, "expected a value, got ','"},
        {TXT("{\"a\":}"), 1, 6, "expected a value, got '}'"},
        {TXT("{\"a\"}"), 1, 5, "expected ':'"},
        {TXT("{1:2}"), 1, 2, "expected a member name"},
        {TXT("{\n  \"a\": 1,\n  \"b\" 2\n}"), 3, 7, "expected ':' after the member name, got '2'"},
        {TXT("{\r\n\"a\" 2}"), 2, 5, "expected ':'"},
        {TXT("[\r1 2]"), 2, 3, "expected ',' or ']'"},
        {TXT("[\"\xC3\xA9\xC3\xA9\" x]"), 1, 7, "got 'x'"},
        {TXT("\xEF\xBB\xBF[1,]"), 1, 4, "trailing commas"},
        {TXT("[1,\n2,\n\n  3,]"), 4, 5, "trailing commas"},
    };
    size_t i;
    Parsed p;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const BadCase *c = &cases[i];
        int rc = parse(&p, c->text, c->len, 0);
        int ok = rc == -1 && p.err.line == c->line && p.err.column == c->column &&
                 strstr(p.err.message, c->contains) != NULL && strchr(p.err.message, '\n') == NULL &&
                 kc_json_root(&p.doc) == NULL;
        if (!ok) {
            printf("  case %lu: rc %d at %d:%d '%s'; expected %d:%d '%s'\n", (unsigned long)i, rc, p.err.line,
                   p.err.column, p.err.message, c->line, c->column, c->contains);
        }
        CHECK(t, ok);
        done(&p);
    }
}

static char *repeat(const char *piece, size_t times, const char *prefix, const char *suffix)
{
    size_t n = strlen(piece);
    size_t np = strlen(prefix);
    size_t ns = strlen(suffix);
    char *s = (char *)malloc(np + n * times + ns + 1);
    size_t i;
    if (s == NULL) {
        printf("out of memory\n");
        exit(2);
    }
    memcpy(s, prefix, np);
    for (i = 0; i < times; i++) {
        memcpy(s + np + i * n, piece, n);
    }
    memcpy(s + np + n * times, suffix, ns + 1);
    return s;
}

/* "[[[...1...]]]" with depth levels */
static char *nested(size_t depth, char open, char close)
{
    char *s = (char *)malloc(6 * depth + 8);
    size_t i;
    size_t o = 0;
    if (s == NULL) {
        printf("out of memory\n");
        exit(2);
    }
    for (i = 0; i < depth; i++) {
        s[o++] = open;
        if (open == '{') {
            memcpy(s + o, "\"k\":", 4);
            o += 4;
        }
    }
    s[o++] = '1';
    for (i = 0; i < depth; i++) {
        s[o++] = close;
    }
    s[o] = '\0';
    return s;
}

static void test_depth(T *t)
{
    Parsed p;
    char *s;
    size_t i;
    const KcJsonNode *n;
    s = nested(5, '[', ']');
    CHECK(t, parse(&p, s, strlen(s), 5) == 0);
    n = kc_json_root(&p.doc);
    for (i = 0; i < 5 && n != NULL; i++) {
        n = kc_json_at(&p.doc, n, 0);
    }
    CHECK(t, n != NULL && num(n) == 1.0);
    done(&p);
    free(s);
    s = nested(6, '[', ']');
    CHECK(t, parse(&p, s, strlen(s), 5) == -1 && p.err.column == 6 &&
                 strstr(p.err.message, "nesting too deep (more than 5 levels") != NULL);
    done(&p);
    free(s);
    s = nested(KC_JSON_DEFAULT_MAX_DEPTH, '{', '}');
    CHECK(t, parse(&p, s, strlen(s), 0) == 0);
    done(&p);
    free(s);
    s = nested(KC_JSON_DEFAULT_MAX_DEPTH + 1, '{', '}');
    CHECK(t, parse(&p, s, strlen(s), 0) == -1 && strstr(p.err.message, "nesting too deep") != NULL);
    done(&p);
    free(s);
    /* a very deep text fails cleanly (no stack overflow), also when the limit asked for is huge */
    s = repeat("[", 200000, "", "");
    CHECK(t, parse(&p, s, strlen(s), 0) == -1 && p.err.column == KC_JSON_DEFAULT_MAX_DEPTH + 1 &&
                 strstr(p.err.message, "nesting too deep") != NULL);
    done(&p);
    CHECK(t, parse(&p, s, strlen(s), 1000000) == -1 && p.err.column == KC_JSON_DEPTH_LIMIT + 1 &&
                 strstr(p.err.message, "nesting too deep") != NULL);
    done(&p);
    free(s);
    s = nested(KC_JSON_DEPTH_LIMIT, '[', ']');
    CHECK(t, parse(&p, s, strlen(s), KC_JSON_DEPTH_LIMIT) == 0);
    done(&p);
    free(s);
    /* unclosed containers with a bound-sized pool: the syntax error, not a pool error */
    s = repeat("[", KC_JSON_DEPTH_LIMIT, "", "");
    CHECK(t, parse(&p, s, strlen(s), KC_JSON_DEPTH_LIMIT) == -1 &&
                 strstr(p.err.message, "expected a value, got end of input") != NULL);
    done(&p);
    free(s);
}

static void test_long_strings(T *t)
{
    Parsed p;
    size_t n = 1u << 20;
    char *s = repeat("a", n, "\"", "\"");
    char *k;
    size_t len;
    const char *v;
    CHECK(t, parse(&p, s, strlen(s), 0) == 0);
    v = kc_json_string(&p.doc, kc_json_root(&p.doc), &len);
    CHECK(t, v != NULL && len == n && v[0] == 'a' && v[n - 1] == 'a' && v[n] == '\0');
    done(&p);
    free(s);
    /* escapes throughout: 6 source bytes -> 2 bytes each */
    s = repeat("\\u00e9", 100000, "[\"", "\"]");
    CHECK(t, parse(&p, s, strlen(s), 0) == 0);
    v = kc_json_string(&p.doc, kc_json_at(&p.doc, kc_json_root(&p.doc), 0), &len);
    CHECK(t, v != NULL && len == 200000 && (unsigned char)v[0] == 0xC3 && (unsigned char)v[199999] == 0xA9);
    done(&p);
    free(s);
    /* a long member name, found again by lookup; its duplicate is reported shortened on one line */
    k = repeat("k", 100000, "", "");
    s = (char *)malloc(2 * 100000 + 32);
    if (s == NULL) {
        exit(2);
    }
    sprintf(s, "{\"%s\": 7}", k);
    CHECK(t, parse(&p, s, strlen(s), 0) == 0 && num(kc_json_get(&p.doc, kc_json_root(&p.doc), k)) == 7.0);
    done(&p);
    sprintf(s, "{\"%s\": 7, \"%s\": 8}", k, k);
    CHECK(t, parse(&p, s, strlen(s), 0) == -1 && strstr(p.err.message, "duplicate member name 'kkkk") != NULL &&
                 strstr(p.err.message, "...'") != NULL && strlen(p.err.message) < sizeof p.err.message);
    done(&p);
    free(s);
    free(k);
    /* many members and elements */
    s = repeat("1,", 300000, "[", "1]");
    CHECK(t, parse(&p, s, strlen(s), 0) == 0 && kc_json_count(kc_json_root(&p.doc)) == 300001);
    done(&p);
    free(s);
}

static void test_many_members(T *t)
{
    Parsed p;
    size_t n = 50000;
    size_t i;
    size_t o = 1;
    char *s = (char *)malloc(n * 24 + 8);
    int ok = 1;
    char key[32];
    if (s == NULL) {
        exit(2);
    }
    s[0] = '{';
    for (i = 0; i < n; i++) {
        o += (size_t)sprintf(s + o, "%s\"m%lu\":%lu", i > 0 ? "," : "", (unsigned long)i, (unsigned long)i);
    }
    s[o++] = '}';
    s[o] = '\0';
    CHECK(t, parse(&p, s, o, 0) == 0 && kc_json_count(kc_json_root(&p.doc)) == n);
    for (i = 0; i < n; i += 997) {
        sprintf(key, "m%lu", (unsigned long)i);
        ok = ok && num(kc_json_get(&p.doc, kc_json_root(&p.doc), key)) == (double)i;
    }
    CHECK(t, ok);
    CHECK(t, kc_json_get(&p.doc, kc_json_root(&p.doc), "m50000") == NULL);
    done(&p);
    /* a duplicate far away from the first */
    o--;
    o += (size_t)sprintf(s + o, ",\"m17\":0}");
    CHECK(t, parse(&p, s, o, 0) == -1 && strstr(p.err.message, "duplicate member name 'm17'") != NULL);
    done(&p);
    free(s);
}

static void test_small_pool(T *t)
{
    KcJsonDoc doc;
    KcJsonError err;
    KcJsonNode nodes[2];
    char big[256];
    char chars[8];
    CHECK(t, kc_json_parse(&doc, nodes, 2, big, sizeof big, "[1,2,3]", 7, 0, &err) == -1 &&
                 strstr(err.message, "too many values") != NULL && err.column == 4 && kc_json_root(&doc) == NULL);
    CHECK(t, kc_json_parse(&doc, nodes, 2, chars, sizeof chars, "\"abcdefghij\"", 12, 0, &err) == -1 &&
                 strstr(err.message, "out of string space") != NULL);
    CHECK(t, kc_json_parse(&doc, nodes, 2, chars, sizeof chars, "123456789", 9, 0, &err) == -1 &&
                 strstr(err.message, "out of string space") != NULL);
    CHECK(t, kc_json_parse(&doc, nodes, 2, chars, sizeof chars, "[\"ab\"]", 6, 0, &err) == 0 &&
                 str_is(&doc, kc_json_at(&doc, kc_json_root(&doc), 0), "ab", 2));
}

static void test_printable_and_position(T *t)
{
    char buf[64];
    char tiny[6];
    int line = 0;
    int col = 0;
    kc_json_printable(buf, sizeof buf, "a\nb\t\\'\x01", 7, 100);
    CHECK(t, strcmp(buf, "a\\nb\\t\\\\\\'\\x01") == 0);
    kc_json_printable(buf, sizeof buf, "abcdef", 6, 3);
    CHECK(t, strcmp(buf, "abc...") == 0);
    kc_json_printable(buf, sizeof buf, "\xC3\xA9\xC3\xA9", 4, 3); /* not cut inside a character */
    CHECK(t, strcmp(buf, "\xC3\xA9...") == 0);
    kc_json_printable(buf, sizeof buf, "\xFF", 1, 10);
    CHECK(t, strcmp(buf, "\\xFF") == 0);
    kc_json_printable(tiny, sizeof tiny, "abcdefgh", 8, 100);
    CHECK(t, strlen(tiny) < sizeof tiny && strstr(tiny, "...") != NULL);
    kc_json_printable(buf, sizeof buf, NULL, 5, 10);
    CHECK(t, buf[0] == '\0');
    kc_json_printable(buf, 1, "abc", 3, 10);
    CHECK(t, buf[0] == '\0');
    kc_json_position("ab\ncd", 5, 4, &line, &col);
    CHECK(t, line == 2 && col == 2);
    kc_json_position("ab\r\ncd", 6, 5, &line, &col);
    CHECK(t, line == 2 && col == 2);
    kc_json_position("\xC3\xA9x", 3, 2, &line, &col);
    CHECK(t, line == 1 && col == 2);
    kc_json_position("abc", 3, 99, &line, &col);
    CHECK(t, line == 1 && col == 4);
}

static void test_cycles(T *t)
{
    const char *text = "{\"name\": \"cycle\", \"values\": [1, 2.5, -3e2, true, null],\n"
                       " \"nested\": {\"a\": {\"b\": {\"c\": \"\\u00e9\\n\"}}}, \"list\": [[], {}, [[]]]}";
    const char *bad = "{\"name\": \"cycle\", \"values\": [1, 2.5, -3e2, true, null,]}";
    int i;
    int ok = 1;
    for (i = 0; i < 1000; i++) {
        Parsed p;
        const KcJsonNode *c;
        ok = ok && parse_str(&p, text) == 0;
        c = kc_json_get(&p.doc, kc_json_get(&p.doc, kc_json_get(&p.doc, kc_json_get(&p.doc, kc_json_root(&p.doc),
                                                                                       "nested"), "a"), "b"), "c");
        ok = ok && str_is(&p.doc, c, "\xC3\xA9\n", 3);
        done(&p);
        ok = ok && parse_str(&p, bad) == -1;
        done(&p);
    }
    CHECK(t, ok);
}

int main(void)
{
    T t = {0, 0};
    test_document(&t);
    test_scalars_and_null_arguments(&t);
    test_numbers(&t);
    test_locale(&t);
    test_strings(&t);
    test_malformed(&t);
    test_depth(&t);
    test_long_strings(&t);
    test_many_members(&t);
    test_small_pool(&t);
    test_printable_and_position(&t);
    test_cycles(&t);
    printf("%d passed, %d failed\n", t.passed, t.failed);
    return t.failed == 0 ? 0 : 1;
}
