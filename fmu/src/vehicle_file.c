/* vehicle_file.c -- reads and checks a vehicle file against the generated schema; see vehicle_file.h. */
#include "vehicle_file.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"

#ifdef _WIN32
#define WIN32_LEAN_AND_MEAN
#define NOMINMAX
#include <windows.h>
#endif

#define KC_VEHICLE_PATH_MAX 256 /* longest dotted key compared with the schema (longer ones are unknown) */
#define KC_VEHICLE_SHOW_MAX 80  /* bytes of a name or value from the file shown in a message */
#define KC_VEHICLE_EDIT_MAX 64  /* bytes compared when looking for the nearest valid key */

typedef struct Reader {
    const char *source;
    char *err;
    size_t errlen;
    const KcJsonDoc *doc;
} Reader;

#if defined(__GNUC__)
static int report(const Reader *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#endif

/* Writes "vehicle file '<source>': <message>" into the caller's buffer; always returns -1. */
static int report(const Reader *r, const char *fmt, ...)
{
    char shown[448];
    int n;
    va_list ap;
    if (r->err == NULL || r->errlen == 0) {
        return -1;
    }
    kc_json_printable(shown, sizeof shown, r->source, strlen(r->source), 400);
    n = snprintf(r->err, r->errlen, "vehicle file '%s': ", shown);
    if (n >= 0 && (size_t)n < r->errlen) {
        va_start(ap, fmt);
        vsnprintf(r->err + n, r->errlen - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return -1;
}

static int has_unit(const KcVehicleKey *k)
{
    return strcmp(k->unit, "-") != 0;
}

/* "'A', 'B', 'C'" from "A|B|C". */
/* The index of the value s (len bytes) among the enum key's values, or -1. */
static int enum_index(const KcVehicleKey *k, const char *s, size_t len)
{
    const char *e = k->enum_values;
    int index = 0;
    for (;;) {
        size_t elen = strcspn(e, "|");
        if (elen == len && memcmp(e, s, len) == 0) {
            return index;
        }
        if (e[elen] == '\0') {
            return -1;
        }
        e += elen + 1;
        index++;
    }
}

static void enum_list(const KcVehicleKey *k, char *buf, size_t n)
{
    const char *v = k->enum_values;
    size_t o = 0;
    buf[0] = '\0';
    while (o < n) {
        size_t len = strcspn(v, "|");
        int w = snprintf(buf + o, n - o, "%s'%.*s'", o > 0 ? ", " : "", (int)len, v);
        if (w < 0) {
            break;
        }
        o += (size_t)w;
        if (v[len] == '\0') {
            break;
        }
        v += len + 1;
    }
}

/* The deflection and force units of a curve key ("mm->N": "mm" and "N"). */
static void curve_units(const KcVehicleKey *k, char *xu, char *fu, size_t n)
{
    const char *arrow = strstr(k->unit, "->");
    size_t len = arrow != NULL ? (size_t)(arrow - k->unit) : strlen(k->unit);
    snprintf(xu, n, "%.*s", (int)len, k->unit);
    snprintf(fu, n, "%s", arrow != NULL ? arrow + 2 : "");
}

/* "a table of 2 to 32 [deflection, force] pairs (mm, N)". */
static void describe_curve(const KcVehicleKey *k, char *buf, size_t n)
{
    char xu[16], fu[16];
    curve_units(k, xu, fu, sizeof xu);
    snprintf(buf, n, "a table of 2 to %d [deflection, force] pairs (%s, %s)", KC_VEHICLE_CURVE_POINTS, xu, fu);
}

/* What a key holds, for "missing key" messages: "a number in N/mm", "an array of 3 numbers in mm", ... */
static void describe_kind(const KcVehicleKey *k, char *buf, size_t n)
{
    char list[256];
    switch (k->type) {
    case KC_VEHICLE_STRING:
        snprintf(buf, n, "a string");
        break;
    case KC_VEHICLE_NUMBER:
        snprintf(buf, n, "a number%s%s", has_unit(k) ? " in " : "", has_unit(k) ? k->unit : "");
        break;
    case KC_VEHICLE_VEC3:
        snprintf(buf, n, "an array of 3 numbers%s%s", has_unit(k) ? " in " : "", has_unit(k) ? k->unit : "");
        break;
    case KC_VEHICLE_ENUM:
        enum_list(k, list, sizeof list);
        snprintf(buf, n, "one of %s", list);
        break;
    case KC_VEHICLE_CURVE:
        describe_curve(k, buf, n);
        break;
    }
}

/* The accepted numbers of a key: "a number in [0.1, 1000] N/mm", "a number >= 0 kg", "a number in mm". */
static void describe_number(const KcVehicleKey *k, char *buf, size_t n)
{
    int lo = isfinite(k->min);
    int hi = isfinite(k->max);
    const char *sep = has_unit(k) ? " " : "";
    const char *unit = has_unit(k) ? k->unit : "";
    if (lo && hi) {
        snprintf(buf, n, "a number in [%.10g, %.10g]%s%s", k->min, k->max, sep, unit);
    } else if (lo) {
        snprintf(buf, n, "a number >= %.10g%s%s", k->min, sep, unit);
    } else if (hi) {
        snprintf(buf, n, "a number <= %.10g%s%s", k->max, sep, unit);
    } else if (has_unit(k)) {
        snprintf(buf, n, "a number in %s", unit);
    } else {
        snprintf(buf, n, "a number");
    }
}

/* What a value of the file is, for "got ..." in messages: "-5", "a string", "an array of 2 values". */
static void describe_got(const Reader *r, const KcJsonNode *v, char *buf, size_t n)
{
    size_t len = 0;
    const char *text;
    if (v->type == KC_JSON_NUMBER) {
        text = kc_json_number_text(r->doc, v, &len);
        kc_json_printable(buf, n, text, len, KC_VEHICLE_SHOW_MAX);
    } else if (v->type == KC_JSON_ARRAY && kc_json_count(v) == 0) {
        snprintf(buf, n, "an empty array");
    } else if (v->type == KC_JSON_ARRAY) {
        snprintf(buf, n, "an array of %lu value%s", (unsigned long)kc_json_count(v),
                 kc_json_count(v) == 1 ? "" : "s");
    } else {
        snprintf(buf, n, "%s", kc_json_type_name(v->type));
    }
}

/* Optimal string alignment distance (edits and adjacent transpositions) of a and b, each compared
 * on its first KC_VEHICLE_EDIT_MAX bytes. */
static size_t edit_distance(const char *a, size_t na, const char *b, size_t nb)
{
    size_t rows[3][KC_VEHICLE_EDIT_MAX + 1];
    size_t *before = rows[0];
    size_t *prev = rows[1];
    size_t *cur = rows[2];
    size_t i;
    size_t j;
    if (na > KC_VEHICLE_EDIT_MAX) {
        na = KC_VEHICLE_EDIT_MAX;
    }
    if (nb > KC_VEHICLE_EDIT_MAX) {
        nb = KC_VEHICLE_EDIT_MAX;
    }
    for (j = 0; j <= nb; j++) {
        rows[0][j] = 0;
        prev[j] = j;
    }
    for (i = 1; i <= na; i++) {
        size_t *t;
        cur[0] = i;
        for (j = 1; j <= nb; j++) {
            size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            size_t v = prev[j] + 1;
            if (cur[j - 1] + 1 < v) {
                v = cur[j - 1] + 1;
            }
            if (prev[j - 1] + cost < v) {
                v = prev[j - 1] + cost;
            }
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && before[j - 2] + 1 < v) {
                v = before[j - 2] + 1;
            }
            cur[j] = v;
        }
        t = before;
        before = prev;
        prev = cur;
        cur = t;
    }
    return prev[nb];
}

/* The valid name at the level below parent (parent[0..plen), empty for the top level) nearest to name, or,
 * when none is close, the same name elsewhere in the schema;
 * written as a full dotted key into out. */
static void suggest(const char *parent, size_t plen, const char *name, size_t nlen, char *out, size_t n)
{
    size_t best = (size_t)-1;
    size_t i;
    out[0] = '\0';
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const char *k = kc_vehicle_keys[i].key;
        const char *seg = k;
        size_t seglen;
        size_t d;
        if (plen > 0) {
            if (strlen(k) <= plen || memcmp(k, parent, plen) != 0 || k[plen] != '.') {
                continue;
            }
            seg = k + plen + 1;
        }
        seglen = strcspn(seg, ".");
        d = edit_distance(name, nlen, seg, seglen);
        if (d < best) {
            best = d;
            snprintf(out, n, "%.*s", (int)((size_t)(seg - k) + seglen), k);
        }
    }
    if (best <= 2) {
        return;
    }
    /* nothing close at this level: the same name at another place ("spring" -> "front.spring") */
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const char *k = kc_vehicle_keys[i].key;
        const char *seg = k;
        for (;;) {
            size_t seglen = strcspn(seg, ".");
            if (seglen == nlen && memcmp(seg, name, nlen) == 0) {
                snprintf(out, n, "%.*s", (int)((size_t)(seg - k) + seglen), k);
                return;
            }
            if (seg[seglen] == '\0') {
                break;
            }
            seg += seglen + 1;
        }
    }
}

enum { PATH_UNKNOWN = 0, PATH_OBJECT = 1, PATH_KEY = 2 };

/* PATH_KEY if path is a key of the schema, PATH_OBJECT if it is the object holding some keys
 * (*example = one of them), PATH_UNKNOWN otherwise. */
static int classify(const char *path, size_t n, size_t *example)
{
    int found = PATH_UNKNOWN;
    size_t i;
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const char *k = kc_vehicle_keys[i].key;
        size_t kl = strlen(k);
        if (kl == n && memcmp(k, path, n) == 0) {
            return PATH_KEY;
        }
        if (found == PATH_UNKNOWN && kl > n && memcmp(k, path, n) == 0 && k[n] == '.') {
            found = PATH_OBJECT;
            *example = i;
        }
    }
    return found;
}

/* Checks that every member of obj (the object at path[0..plen)) is a key of the schema or an object on
 * the way to one, recursively. path has room for KC_VEHICLE_PATH_MAX bytes. */
static int check_members(const Reader *r, const KcJsonNode *obj, char *path, size_t plen)
{
    const KcJsonNode *m;
    for (m = kc_json_first(r->doc, obj); m != NULL; m = kc_json_next(r->doc, m)) {
        size_t nlen = 0;
        const char *name = kc_json_key(r->doc, m, &nlen);
        size_t sep = plen > 0 ? 1 : 0;
        size_t full = plen + sep + nlen;
        size_t example = 0;
        int cls = PATH_UNKNOWN;
        char shown[KC_VEHICLE_SHOW_MAX + 8];
        kc_json_printable(shown, sizeof shown, name, nlen, KC_VEHICLE_SHOW_MAX);
        if (memchr(name, '.', nlen) != NULL) {
            if (plen == 0) {
                return report(r, "member name '%s' contains '.': write the dotted key as nested objects", shown);
            }
            return report(r, "member name '%s' in '%.*s' contains '.': write the dotted key as nested objects",
                          shown, (int)plen, path);
        }
        if (full < KC_VEHICLE_PATH_MAX) {
            if (sep) {
                path[plen] = '.';
            }
            memcpy(path + plen + sep, name, nlen);
            cls = classify(path, full, &example);
        }
        if (cls == PATH_UNKNOWN) {
            char nearest[KC_VEHICLE_PATH_MAX];
            suggest(path, plen, name, nlen, nearest, sizeof nearest);
            if (nearest[0] == '\0') {
                return report(r, "unknown key '%.*s%s%s'", (int)plen, path, sep ? "." : "", shown);
            }
            return report(r, "unknown key '%.*s%s%s' (did you mean '%s'?)", (int)plen, path, sep ? "." : "",
                          shown, nearest);
        }
        if (cls == PATH_OBJECT) {
            if (m->type != KC_JSON_OBJECT) {
                return report(r, "key '%.*s': expected an object (holding keys such as '%s'), got %s", (int)full,
                              path, kc_vehicle_keys[example].key, kc_json_type_name(m->type));
            }
            if (check_members(r, m, path, full) != 0) {
                return -1;
            }
        }
    }
    return 0;
}

/* The value of a dotted key, NULL if absent (or if an object on the way is not an object). */
static const KcJsonNode *lookup(const KcJsonDoc *doc, const char *key)
{
    const KcJsonNode *n = kc_json_root(doc);
    const char *seg = key;
    for (;;) {
        size_t len = strcspn(seg, ".");
        n = kc_json_getn(doc, n, seg, len);
        if (n == NULL || seg[len] == '\0') {
            return n;
        }
        seg += len + 1;
    }
}

/* A number of key k (where: "" or ", component 2 (y)"), range-checked in file units, stored in SI. */
static int read_number(const Reader *r, const KcVehicleKey *k, const KcJsonNode *v, const char *where,
                       double *out)
{
    char expect[160];
    char got[KC_VEHICLE_SHOW_MAX + 8];
    double si;
    describe_number(k, expect, sizeof expect);
    describe_got(r, v, got, sizeof got);
    if (v->type != KC_JSON_NUMBER) {
        return report(r, "key '%s'%s: expected %s, got %s", k->key, where, expect, got);
    }
    if (!isfinite(v->number)) {
        return report(r, "key '%s'%s: expected a finite number, got %s (beyond the range of a double)", k->key,
                      where, got);
    }
    if (v->number < k->min || v->number > k->max) {
        return report(r, "key '%s'%s: expected %s, got %s", k->key, where, expect, got);
    }
    si = v->number * k->to_si;
    if (!isfinite(si)) {
        return report(r, "key '%s'%s: %s %s is beyond the range of a double in %s", k->key, where, got, k->unit,
                      k->si_unit);
    }
    *out = si;
    return 0;
}

/* One number of a curve point (what: "deflection" or "force"), in file units. */
static int read_curve_number(const Reader *r, const KcVehicleKey *k, const KcJsonNode *v, int point,
                             const char *what, const char *unit, double *out)
{
    char got[KC_VEHICLE_SHOW_MAX + 8];
    describe_got(r, v, got, sizeof got);
    if (v->type != KC_JSON_NUMBER) {
        return report(r, "key '%s', point %d: expected a number in %s (the %s), got %s", k->key, point, unit, what,
                      got);
    }
    if (!isfinite(v->number)) {
        return report(r, "key '%s', point %d: expected a finite number, got %s (beyond the range of a double)",
                      k->key, point, got);
    }
    *out = v->number;
    return 0;
}

/* A force-deflection table: points checked in file units, stored in SI, a half table mirrored. */
static int read_curve(const Reader *r, const KcVehicleKey *k, const KcJsonNode *v, KcVehicleCurve *c)
{
    char got[KC_VEHICLE_SHOW_MAX + 8], what[128], xu[16], fu[16];
    double x[KC_VEHICLE_CURVE_POINTS], f[KC_VEHICLE_CURVE_POINTS];
    size_t count = v->type == KC_JSON_ARRAY ? kc_json_count(v) : 0;
    int n, i, zero = -1;
    curve_units(k, xu, fu, sizeof xu);
    if (v->type != KC_JSON_ARRAY || count < 2 || count > KC_VEHICLE_CURVE_POINTS) {
        describe_curve(k, what, sizeof what);
        describe_got(r, v, got, sizeof got);
        return report(r, "key '%s': expected %s, got %s", k->key, what, got);
    }
    n = (int)count;
    for (i = 0; i < n; i++) {
        const KcJsonNode *pt = kc_json_at(r->doc, v, (size_t)i);
        if (pt->type != KC_JSON_ARRAY || kc_json_count(pt) != 2) {
            describe_got(r, pt, got, sizeof got);
            return report(r, "key '%s', point %d: expected a pair [deflection, force] (%s, %s), got %s", k->key,
                          i + 1, xu, fu, got);
        }
        if (read_curve_number(r, k, kc_json_at(r->doc, pt, 0), i + 1, "deflection", xu, &x[i]) != 0
            || read_curve_number(r, k, kc_json_at(r->doc, pt, 1), i + 1, "force", fu, &f[i]) != 0) {
            return -1;
        }
        if (i > 0 && !(x[i] > x[i - 1])) {
            return report(r, "key '%s', point %d: deflections must increase from point to point, got %.10g %s "
                          "after %.10g %s", k->key, i + 1, x[i], xu, x[i - 1], xu);
        }
        if (i > 0 && !(f[i] > f[i - 1])) {
            return report(r, "key '%s', point %d: forces must increase with the deflection (a positive rate "
                          "everywhere), got %.10g %s after %.10g %s", k->key, i + 1, f[i], fu, f[i - 1], fu);
        }
        if (x[i] == 0.0) {
            zero = i;
        }
    }
    if (zero < 0) {
        return report(r, "key '%s': the table must pass through [0, 0] (no load at zero deflection), but no "
                      "point has deflection 0", k->key);
    }
    if (f[zero] != 0.0) {
        return report(r, "key '%s', point %d: the table must pass through [0, 0] (no load at zero deflection), "
                      "got %.10g %s at deflection 0", k->key, zero + 1, f[zero], fu);
    }
    memset(c, 0, sizeof *c);
    if (zero == 0) { /* a half table: the bushing is the same both ways */
        for (i = n - 1; i > 0; i--) {
            c->x[c->n] = -x[i] * k->to_si;
            c->f[c->n] = -f[i] * k->force_to_si;
            c->n++;
        }
    }
    for (i = 0; i < n; i++) {
        c->x[c->n] = x[i] * k->to_si;
        c->f[c->n] = f[i] * k->force_to_si;
        c->n++;
    }
    return 0;
}

static int read_key(const Reader *r, const KcVehicleKey *k, const KcJsonNode *v, char *field)
{
    char got[KC_VEHICLE_SHOW_MAX + 8];
    char list[256];
    const char *s;
    size_t len;
    size_t i;
    double x;
    switch (k->type) {
    case KC_VEHICLE_NUMBER:
        if (read_number(r, k, v, "", &x) != 0) {
            return -1;
        }
        memcpy(field, &x, sizeof x);
        return 0;
    case KC_VEHICLE_VEC3:
        if (v->type != KC_JSON_ARRAY || kc_json_count(v) != 3) {
            describe_got(r, v, got, sizeof got);
            return report(r, "key '%s': expected an array of 3 numbers%s%s%s, got %s", k->key,
                          has_unit(k) ? " (" : "", has_unit(k) ? k->unit : "", has_unit(k) ? ")" : "", got);
        }
        for (i = 0; i < 3; i++) {
            char where[32];
            snprintf(where, sizeof where, ", component %d (%c)", (int)i + 1, "xyz"[i]);
            if (read_number(r, k, kc_json_at(r->doc, v, i), where, &x) != 0) {
                return -1;
            }
            memcpy(field + i * sizeof x, &x, sizeof x);
        }
        return 0;
    case KC_VEHICLE_STRING:
        s = kc_json_string(r->doc, v, &len);
        if (s == NULL) {
            return report(r, "key '%s': expected a string, got %s", k->key, kc_json_type_name(v->type));
        }
        if (memchr(s, '\0', len) != NULL) {
            const char *nul = (const char *)memchr(s, '\0', len);
            return report(r, "key '%s': expected a string without NUL characters, got one with \\u0000 at "
                          "byte %lu", k->key, (unsigned long)(nul - s));
        }
        if (len >= KC_VEHICLE_STRING_CAPACITY) {
            return report(r, "key '%s': expected a string of at most %d bytes, got %lu bytes", k->key,
                          KC_VEHICLE_STRING_CAPACITY - 1, (unsigned long)len);
        }
        memcpy(field, s, len + 1);
        return 0;
    case KC_VEHICLE_ENUM: {
        int index;
        enum_list(k, list, sizeof list);
        s = kc_json_string(r->doc, v, &len);
        if (s == NULL) {
            return report(r, "key '%s': expected one of %s, got %s", k->key, list, kc_json_type_name(v->type));
        }
        index = enum_index(k, s, len);
        if (index >= 0) {
            memcpy(field, &index, sizeof index);
            return 0;
        }
        kc_json_printable(got, sizeof got, s, len, KC_VEHICLE_SHOW_MAX);
        return report(r, "key '%s': expected one of %s, got '%s'", k->key, list, got);
    }
    case KC_VEHICLE_CURVE: {
        KcVehicleCurve c;
        if (read_curve(r, k, v, &c) != 0) {
            return -1;
        }
        memcpy(field, &c, sizeof c);
        return 0;
    }
    }
    return report(r, "key '%s': unsupported schema type %d", k->key, (int)k->type);
}

/* The value of the enum key k in the file as its text (when absent, an optional key's first value), and
 * its index; -1 when the value is not one of the key's or a required key is absent (reported elsewhere). */
static int enum_value(const Reader *r, const KcVehicleKey *k, char *buf, size_t n)
{
    const KcJsonNode *v = lookup(r->doc, k->key);
    size_t len = 0;
    const char *s;
    int index;
    if (v == NULL) {
        if (k->required) {
            return -1; /* reported missing */
        }
        len = strcspn(k->enum_values, "|");
        snprintf(buf, n, "%.*s", (int)len, k->enum_values);
        return 0;
    }
    s = kc_json_string(r->doc, v, &len);
    index = s == NULL ? -1 : enum_index(k, s, len);
    if (index >= 0) {
        snprintf(buf, n, "%.*s", (int)len, s);
    }
    return index;
}

/* A conditional key (when_key >= 0) applies: 1 when its chooser's value has its bit in when_mask, 0 when
 * not, -1 when the chooser's value is not valid (reported when it is read); 1 for every other key. The
 * chooser's value text goes to value. */
static int applies(const Reader *r, const KcVehicleKey *k, char *value, size_t n)
{
    int index;
    if (k->when_key < 0) {
        return 1;
    }
    index = enum_value(r, &kc_vehicle_keys[k->when_key], value, n);
    if (index < 0) {
        return -1;
    }
    return (int)((k->when_mask >> index) & 1ul);
}

/* The values of the chooser for which the conditional key k applies, "a|b" (the text of the schema). */
static void when_values(const KcVehicleKey *k, char *buf, size_t n)
{
    const char *e = kc_vehicle_keys[k->when_key].enum_values;
    size_t used = 0;
    int index = 0;
    buf[0] = '\0';
    for (;;) {
        size_t elen = strcspn(e, "|");
        if ((k->when_mask >> index) & 1ul) {
            int w = snprintf(buf + used, n - used, "%s%.*s", used ? "|" : "", (int)elen, e);
            if (w < 0 || (size_t)w >= n - used) {
                return;
            }
            used += (size_t)w;
        }
        if (e[elen] == '\0') {
            return;
        }
        e += elen + 1;
        index++;
    }
}

static int read_vehicle(const Reader *r, KcVehicleParams *p)
{
    const KcJsonNode *root = kc_json_root(r->doc);
    char path[KC_VEHICLE_PATH_MAX];
    size_t i;
    size_t missing = 0;
    size_t first = 0;
    if (root->type != KC_JSON_OBJECT) {
        return report(r, "expected a JSON object at the top level, got %s", kc_json_type_name(root->type));
    }
    if (check_members(r, root, path, 0) != 0) {
        return -1;
    }
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) { /* a key of another template or variant: refused by name */
        const KcVehicleKey *k = &kc_vehicle_keys[i];
        char value[64];
        char wanted[256];
        if (k->when_key >= 0 && applies(r, k, value, sizeof value) == 0 && lookup(r->doc, k->key) != NULL) {
            when_values(k, wanted, sizeof wanted);
            return report(r, "key '%s': not used when '%s' is '%s' (it belongs to '%s' = %s); remove it",
                          k->key, kc_vehicle_keys[k->when_key].key, value, kc_vehicle_keys[k->when_key].key, wanted);
        }
    }
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        char value[64];
        if (kc_vehicle_keys[i].required && lookup(r->doc, kc_vehicle_keys[i].key) == NULL
            && applies(r, &kc_vehicle_keys[i], value, sizeof value) == 1) {
            if (missing == 0) {
                first = i;
            }
            missing++;
        }
    }
    if (missing > 0) {
        const KcVehicleKey *k = &kc_vehicle_keys[first];
        char what[320];
        char condition[160] = "";
        describe_kind(k, what, sizeof what);
        if (k->when_key >= 0) {
            char value[64];
            applies(r, k, value, sizeof value);
            snprintf(condition, sizeof condition, ", required when '%s' is '%s'", kc_vehicle_keys[k->when_key].key,
                     value);
        }
        if (missing == 1) {
            return report(r, "missing key '%s' (%s: %s)%s", k->key, k->description, what, condition);
        }
        return report(r, "missing key '%s' (%s: %s)%s, and %lu more required keys are missing", k->key,
                      k->description, what, condition, (unsigned long)(missing - 1));
    }
    memset(p, 0, sizeof *p);
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const KcJsonNode *v = lookup(r->doc, kc_vehicle_keys[i].key);
        if (v != NULL && read_key(r, &kc_vehicle_keys[i], v, (char *)p + kc_vehicle_keys[i].offset) != 0) {
            return -1;
        }
    }
    return 0;
}

#define KC_VEHICLE_GRAVITY 9.80665 /* m/s^2, as the model (vehicle_model.h) */
#define KC_VEHICLE_DESIGN_DEFLECTION_MAX 3.0 /* tyre deflection at design, in static deflections */
#define KC_VEHICLE_DESIGN_RADIUS_SHARE 0.1 /* ... or in unloaded radii, whichever allows more */

/* A wheel centre must stand at about the tyre's loaded radius above the pads (z = 0): the file gives
 * the design (loaded) position. One far lower would have the tyre carry many times the car's weight at
 * design, and settling would then lift the body by the difference without a word. Refused when the
 * tyre would be compressed by more than three times its static deflection under the corner's share of the
 * weight (from the mass, the centre of gravity and the wheel centres), or by more than a tenth of its
 * unloaded radius where that allows more (a stiff or rigid tyre has almost no static deflection, and a
 * design position a few millimetres off is no error); the share is the larger of the
 * axle's two sides. Skipped when the wheelbase, the track or the share is not positive, or when the
 * unsprung and arm masses leave the body less than 5 % of the total: the model's geometry and mass-split
 * checks report those files. kcengine/vehicle.py applies the same rule in the same words. */
static int check_wheel_centre(const Reader *r, const KcVehicleParams *p, const char *axle, const double wc[3],
                              double radius, double rate, double axle_share)
{
    double weight = p->mass_total * KC_VEHICLE_GRAVITY;
    double half_track = wc[1];
    double side_share = half_track > 0.0 ? (half_track + fabs(p->mass_cog_y)) / (2.0 * half_track) : 0.0;
    double load = weight * axle_share * side_share;
    double static_deflection;
    double allowed;
    double min_z;
    if (!(load > 0.0) || !(rate > 0.0)) {
        return 0;
    }
    static_deflection = load / rate;
    allowed = fmax(KC_VEHICLE_DESIGN_DEFLECTION_MAX * static_deflection, KC_VEHICLE_DESIGN_RADIUS_SHARE * radius);
    min_z = radius - allowed;
    if (wc[2] >= min_z) {
        return 0;
    }
    return report(r, "key '%s.hardpoints.wheel_center', component 3 (z): expected a wheel-centre height of at "
                  "least %.1f mm at the design (loaded) position, got %.1f mm: the tyre ('%s.tyre.unloaded_radius_mm' "
                  "%.1f mm, '%s.tyre.vertical_rate_N_per_mm' %.1f N/mm) would be compressed by %.1f mm, more than "
                  "%.1f mm (the larger of %g times its static deflection of %.1f mm under the corner's share of the "
                  "weight, %.0f N, and %g of its unloaded radius)",
                  axle, min_z * 1e3, wc[2] * 1e3, axle, radius * 1e3, axle, rate * 1e-3, (radius - wc[2]) * 1e3,
                  allowed * 1e3, KC_VEHICLE_DESIGN_DEFLECTION_MAX, static_deflection * 1e3, load,
                  KC_VEHICLE_DESIGN_RADIUS_SHARE);
}

/* The rack housing on compliant mounts (any rate or table given; all rates 0 = an ideal housing) needs a
 * radial and a torsional rate (or their tables): nothing else holds the rack across its axis or turning
 * about it, and the equilibrium would be singular. */
static int check_rack_mounts(const Reader *r, const KcVehicleParams *p)
{
    static const char *const prefix = "front.bushings.rack_mounts";
    int radial = p->front_bushings_rack_mounts_radial > 0.0 || p->front_bushings_rack_mounts_radial_curve.n > 0;
    int torsional = p->front_bushings_rack_mounts_torsional > 0.0 || p->front_bushings_rack_mounts_torsional_curve.n > 0;
    int conical = p->front_bushings_rack_mounts_conical > 0.0 || p->front_bushings_rack_mounts_conical_curve.n > 0;
    if (!(radial || torsional || conical)) {
        return 0;
    }
    if (!radial) {
        return report(r, "key '%s.radial_N_per_mm': expected a rate > 0 (or '%s.radial_curve') when the rack "
                      "housing mounts are compliant (another of their rates given; all rates 0 = an ideal housing), "
                      "got 0: nothing else holds the rack across its axis", prefix, prefix);
    }
    if (!torsional) {
        return report(r, "key '%s.torsional_Nm_per_deg': expected a rate > 0 (or '%s.torsional_curve') when the "
                      "rack housing mounts are compliant (another of their rates given; all rates 0 = an ideal "
                      "housing), got 0: nothing else holds the rack turning about its axis", prefix, prefix);
    }
    return 0;
}

/* Rules that join several keys, after each key has passed its own checks. */
static int check_consistency(const Reader *r, const KcVehicleParams *p)
{
    double wheelbase = p->front_hardpoints_wheel_center[0] - p->rear_hardpoints_wheel_center[0];
    double unsprung = 2.0 * (p->front_unsprung_mass + p->front_lca_mass + p->rear_unsprung_mass);
    if (wheelbase > 0.0 && p->mass_total - unsprung > 0.05 * p->mass_total) {
        double front = (p->mass_cog_x - p->rear_hardpoints_wheel_center[0]) / wheelbase;
        if (check_wheel_centre(r, p, "front", p->front_hardpoints_wheel_center, p->front_tyre_unloaded_radius,
                               p->front_tyre_vertical_rate, front) != 0
            || check_wheel_centre(r, p, "rear", p->rear_hardpoints_wheel_center, p->rear_tyre_unloaded_radius,
                                  p->rear_tyre_vertical_rate, 1.0 - front) != 0) {
            return -1;
        }
    }
    return check_rack_mounts(r, p);
}

int kc_vehicle_parse(const char *text, size_t len, const char *source_name, KcVehicleParams *out, char *err,
                     size_t errlen)
{
    Reader r;
    KcJsonDoc doc;
    KcJsonError jerr;
    KcJsonNode *nodes = NULL;
    char *chars = NULL;
    KcVehicleParams *params = NULL;
    size_t n_nodes;
    size_t n_chars;
    int rc = -1;
    r.source = source_name != NULL ? source_name : "(unnamed)";
    r.err = err;
    r.errlen = errlen;
    r.doc = &doc;
    if (err != NULL && errlen > 0) {
        err[0] = '\0';
    }
    if (out == NULL) {
        return report(&r, "no output structure given");
    }
    if (text == NULL && len > 0) {
        return report(&r, "no text given");
    }
    if (len > KC_VEHICLE_MAX_FILE_SIZE) {
        return report(&r, "too large (%lu bytes; a vehicle file may have at most %lu bytes)", (unsigned long)len,
                      (unsigned long)KC_VEHICLE_MAX_FILE_SIZE);
    }
    n_nodes = kc_json_nodes_bound(len);
    n_chars = kc_json_chars_bound(len);
    nodes = (KcJsonNode *)malloc(n_nodes * sizeof *nodes);
    chars = (char *)malloc(n_chars);
    params = (KcVehicleParams *)malloc(sizeof *params);
    if (nodes == NULL || chars == NULL || params == NULL) {
        report(&r, "out of memory (%lu bytes needed to parse it)",
               (unsigned long)(n_nodes * sizeof *nodes + n_chars + sizeof *params));
    } else if (kc_json_parse(&doc, nodes, n_nodes, chars, n_chars, text != NULL ? text : "", len,
                             KC_VEHICLE_MAX_DEPTH, &jerr) != 0) {
        report(&r, "JSON syntax error at line %d, column %d: %s", jerr.line, jerr.column, jerr.message);
    } else if (read_vehicle(&r, params) == 0 && check_consistency(&r, params) == 0) {
        memcpy(out, params, sizeof *out);
        rc = 0;
    }
    free(params);
    free(chars);
    free(nodes);
    return rc;
}

/* Opens path (UTF-8, as FMI strings and the decoded resource URI are) for reading. Windows' fopen reads
 * the bytes in the ANSI code page, so a path with any non-ASCII character (a user named Jürgen, whose
 * profile FMPy unpacks the FMU under) would name another file: there it goes through the UTF-16 API. A
 * path that is not UTF-8 is left to fopen as it is. */
static FILE *open_for_reading(const char *path)
{
#ifdef _WIN32
    int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, NULL, 0);
    if (n > 0) {
        wchar_t *wide = (wchar_t *)malloc((size_t)n * sizeof *wide);
        FILE *f = NULL;
        if (wide == NULL) {
            errno = ENOMEM;
            return NULL;
        }
        if (MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, wide, n) == n) {
            f = _wfopen(wide, L"rb");
        }
        free(wide);
        return f;
    }
#endif
    return fopen(path, "rb");
}

int kc_vehicle_load_file(const char *path, KcVehicleParams *out, char *err, size_t errlen)
{
    Reader r;
    FILE *f;
    char *buf;
    size_t n;
    int rc;
    r.source = path != NULL ? path : "(null)";
    r.err = err;
    r.errlen = errlen;
    r.doc = NULL;
    if (err != NULL && errlen > 0) {
        err[0] = '\0';
    }
    if (path == NULL || path[0] == '\0') {
        return report(&r, "no path given");
    }
    errno = 0;
    f = open_for_reading(path);
    if (f == NULL) {
        return report(&r, "cannot open the file (%s)", errno != 0 ? strerror(errno) : "unknown error");
    }
    buf = (char *)malloc(KC_VEHICLE_MAX_FILE_SIZE + 1);
    if (buf == NULL) {
        fclose(f);
        return report(&r, "out of memory (%lu bytes needed to read it)",
                      (unsigned long)KC_VEHICLE_MAX_FILE_SIZE + 1);
    }
    errno = 0;
    n = fread(buf, 1, KC_VEHICLE_MAX_FILE_SIZE + 1, f);
    if (ferror(f)) {
        int e = errno;
        fclose(f);
        free(buf);
        return report(&r, "cannot read the file (%s)", e != 0 ? strerror(e) : "read error");
    }
    fclose(f);
    if (n > KC_VEHICLE_MAX_FILE_SIZE) {
        free(buf);
        return report(&r, "too large (more than %lu bytes; a vehicle file may have at most %lu bytes)",
                      (unsigned long)KC_VEHICLE_MAX_FILE_SIZE, (unsigned long)KC_VEHICLE_MAX_FILE_SIZE);
    }
    rc = kc_vehicle_parse(buf, n, path, out, err, errlen);
    free(buf);
    return rc;
}
