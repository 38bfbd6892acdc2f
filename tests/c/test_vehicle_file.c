/* test_vehicle_file.c -- tests of fmu/src/vehicle_file.c against the generated schema.
 *
 *   test_vehicle_file [VEHICLE_JSON [SCRATCH_DIR]]   run the tests (defaults: vehicles/compact_car.json, .);
 *                                                    prints "N passed, N failed", exits non-zero on failure
 *   test_vehicle_file --check FILE...                 loads each file, prints one line per file:
 *                                                    "OK" or "ERROR <message>"
 *   test_vehicle_file --dump FILE                     prints "<key> <type> <SI value(s)>" per schema key
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "vehicle_file.h"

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
        printf("FAIL test_vehicle_file.c:%d: %s\n", line, what);
    }
}

#define CHECK(t, cond) check((t), (cond) != 0, #cond, __LINE__)

static void *xmalloc(size_t n)
{
    void *p = malloc(n);
    if (p == NULL) {
        printf("out of memory\n");
        exit(2);
    }
    return p;
}

static char *read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    size_t n;
    if (f == NULL) {
        printf("cannot open %s\n", path);
        exit(2);
    }
    buf = (char *)xmalloc(4u << 20);
    n = fread(buf, 1, (4u << 20) - 1, f);
    fclose(f);
    buf[n] = '\0';
    *len = n;
    return buf;
}

static void write_text(const char *path, const char *text, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (f == NULL || fwrite(text, 1, len, f) != len) {
        printf("cannot write %s\n", path);
        exit(2);
    }
    fclose(f);
}

/* A copy of text with the first occurrence of old replaced by repl (NULL if old is not found). */
static char *replace(const char *text, const char *old, const char *repl)
{
    const char *at = strstr(text, old);
    size_t n0;
    size_t nold = strlen(old);
    size_t nrepl = strlen(repl);
    size_t nrest;
    char *out;
    if (at == NULL) {
        printf("  replace: '%s' not found\n", old);
        return NULL;
    }
    n0 = (size_t)(at - text);
    nrest = strlen(at + nold);
    out = (char *)xmalloc(n0 + nrepl + nrest + 1);
    memcpy(out, text, n0);
    memcpy(out + n0, repl, nrepl);
    memcpy(out + n0 + nrepl, at + nold, nrest + 1);
    return out;
}

static int close_to(double got, double expect)
{
    return fabs(got - expect) <= 1e-12 * fabs(expect) + 1e-300;
}

/* Parses text (from memory, source name "compact_car.json"); returns 1 if it fails with exactly the
 * message expect (or, when prefix_only, a message starting with expect). The message must be one line
 * and out must be unchanged. */
static int fails_with(const char *text, const char *expect, int prefix_only)
{
    static const char prefix[] = "vehicle file 'compact_car.json': ";
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    KcVehicleParams *before = (KcVehicleParams *)xmalloc(sizeof *before);
    char err[1024];
    int rc;
    int ok;
    if (text == NULL) {
        free(p);
        free(before);
        return 0;
    }
    memset(p, 0x5A, sizeof *p);
    memcpy(before, p, sizeof *p);
    rc = kc_vehicle_parse(text, strlen(text), "compact_car.json", p, err, sizeof err);
    ok = rc == -1 && strncmp(err, prefix, sizeof prefix - 1) == 0 && strchr(err, '\n') == NULL &&
         memcmp(p, before, sizeof *p) == 0;
    if (ok) {
        const char *msg = err + sizeof prefix - 1;
        ok = prefix_only ? strncmp(msg, expect, strlen(expect)) == 0 : strcmp(msg, expect) == 0;
    }
    if (!ok) {
        printf("  rc %d, message:  %s\n  expected:        %s%s%s\n", rc, rc == 0 ? "(none)" : err, prefix, expect,
               prefix_only ? "..." : "");
    }
    free(p);
    free(before);
    return ok;
}

/* fails_with on a copy of base with old replaced by repl. */
static int edit_fails_with(const char *base, const char *old, const char *repl, const char *expect, int prefix_only)
{
    char *text = replace(base, old, repl);
    int ok = fails_with(text, expect, prefix_only);
    free(text);
    return ok;
}

static int edit_loads(const char *base, const char *old, const char *repl, KcVehicleParams *p)
{
    char err[1024];
    char *text = replace(base, old, repl);
    int rc;
    if (text == NULL) {
        return 0;
    }
    rc = kc_vehicle_parse(text, strlen(text), "compact_car.json", p, err, sizeof err);
    if (rc != 0) {
        printf("  unexpected error: %s\n", err);
    }
    free(text);
    return rc == 0;
}

static void test_compact_car(T *t, const char *path)
{
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    KcVehicleParams *q = (KcVehicleParams *)xmalloc(sizeof *q);
    char err[512];
    size_t len;
    char *text;
    int rc = kc_vehicle_load_file(path, p, err, sizeof err);
    if (rc != 0) {
        printf("  %s\n", err);
    }
    CHECK(t, rc == 0);
    CHECK(t, err[0] == '\0');
    CHECK(t, strcmp(p->name, "kcrig example compact car") == 0);
    CHECK(t, strncmp(p->source, "Representative B/C-segment hatchback", 36) == 0);
    /* values converted by hand from the file */
    CHECK(t, p->mass_total == 1250.0);                                 /* 1250 kg */
    CHECK(t, close_to(p->mass_cog_x, -0.995));                         /* -995 mm */
    CHECK(t, p->mass_cog_y == 0.0);
    CHECK(t, close_to(p->mass_cog_z, 0.54));                           /* 540 mm */
    CHECK(t, p->front_template == KC_FRONT_TEMPLATE_MACPHERSONSTRUT);
    CHECK(t, p->rear_template == KC_REAR_TEMPLATE_TWISTBEAM);
    CHECK(t, p->front_unsprung_mass == 38.0);
    CHECK(t, p->front_lca_mass == 4.0);
    CHECK(t, close_to(p->front_hardpoints_lca_front[0], 0.020));      /* [20, 380, 230] mm */
    CHECK(t, close_to(p->front_hardpoints_lca_front[1], 0.380));
    CHECK(t, close_to(p->front_hardpoints_lca_front[2], 0.230));
    CHECK(t, close_to(p->front_hardpoints_strut_top[2], 0.880));
    CHECK(t, close_to(p->front_hardpoints_droplink_upper[0], -0.040));
    CHECK(t, close_to(p->rear_hardpoints_pivot[0], -2.080));          /* [-2080, 620, 330] mm */
    CHECK(t, close_to(p->rear_hardpoints_pivot[1], 0.620));
    CHECK(t, close_to(p->rear_hardpoints_pivot[2], 0.330));
    CHECK(t, close_to(p->front_wheel_toe, 1.7453292519943296e-3));     /* 0.10 deg */
    CHECK(t, close_to(p->front_wheel_camber, -8.7266462599716478e-3)); /* -0.50 deg */
    CHECK(t, close_to(p->rear_wheel_camber, -2.0943951023931955e-2));  /* -1.20 deg */
    CHECK(t, close_to(p->front_spring_rate, 28000.0));                 /* 28 N/mm */
    CHECK(t, close_to(p->front_spring_free_length, 0.410));
    CHECK(t, close_to(p->front_bump_stop_rate, 400000.0));             /* 400 N/mm */
    CHECK(t, close_to(p->front_bump_stop_progression, 0.010));
    CHECK(t, close_to(p->front_anti_roll_bar_torsional_rate, 859.43669269623479)); /* 15 N.m/deg */
    CHECK(t, close_to(p->rear_twist_beam_torsional_rate, 1718.8733853924696));     /* 30 N.m/deg */
    CHECK(t, close_to(p->front_steering_rack_travel_per_rev, 0.048));              /* 48 mm/rev */
    CHECK(t, close_to(p->front_tyre_unloaded_radius, 0.316));
    CHECK(t, close_to(p->rear_tyre_vertical_rate, 220000.0));                      /* 220 N/mm */
    /* the same from memory */
    text = read_text(path, &len);
    memset(q, 0, sizeof *q);
    CHECK(t, kc_vehicle_parse(text, len, "compact_car.json", q, err, sizeof err) == 0);
    CHECK(t, memcmp(p, q, sizeof *p) == 0);
    /* not NUL-terminated: parse only the first len bytes of a longer buffer */
    text[len] = 'x';
    CHECK(t, kc_vehicle_parse(text, len, "compact_car.json", q, err, sizeof err) == 0);
    free(text);
    free(p);
    free(q);
}

static void test_schema_table(T *t)
{
    size_t i;
    int ok = 1;
    CHECK(t, kc_vehicle_n_keys == KC_VEHICLE_N_KEYS);
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const KcVehicleKey *k = &kc_vehicle_keys[i];
        size_t size = k->type == KC_VEHICLE_VEC3 ? 3 * sizeof(double)
                      : k->type == KC_VEHICLE_STRING ? KC_VEHICLE_STRING_CAPACITY
                      : k->type == KC_VEHICLE_ENUM ? sizeof(int)
                      : k->type == KC_VEHICLE_CURVE ? sizeof(KcVehicleCurve) : sizeof(double);
        ok = ok && k->offset + size <= sizeof(KcVehicleParams) && k->min <= k->max && k->to_si > 0.0;
        ok = ok && (k->type == KC_VEHICLE_ENUM) == (k->enum_values[0] != '\0');
    }
    CHECK(t, ok);
    CHECK(t, strcmp(kc_vehicle_keys[0].key, "name") == 0 && kc_vehicle_keys[0].type == KC_VEHICLE_STRING);
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const KcVehicleKey *k = &kc_vehicle_keys[i];
        if (strcmp(k->key, "front.anti_roll_bar.torsional_rate_Nm_per_deg") == 0) {
            CHECK(t, close_to(k->to_si, 57.295779513082323) && strcmp(k->unit, "N.m/deg") == 0 &&
                         k->offset == offsetof(KcVehicleParams, front_anti_roll_bar_torsional_rate));
        } else if (strcmp(k->key, "front.wheel.toe_deg") == 0) {
            CHECK(t, close_to(k->to_si, 0.017453292519943295) && k->min == -5.0 && k->max == 5.0);
        } else if (strcmp(k->key, "front.spring.rate_N_per_mm") == 0) {
            CHECK(t, k->to_si == 1000.0 && k->min == 0.1 && k->max == 1000.0 && k->required);
        } else if (strcmp(k->key, "front.steering.rack_travel_per_rev_mm") == 0) {
            CHECK(t, k->to_si == 1e-3 && strcmp(k->unit, "mm/rev") == 0 && strcmp(k->si_unit, "m/rev") == 0);
        } else if (strcmp(k->key, "name") == 0) {
            CHECK(t, k->min == -HUGE_VAL && k->max == HUGE_VAL);
        }
    }
}

static void test_errors(T *t, const char *base)
{
    char *long_name;
    char msg[256];
    size_t i;
    size_t required = 0;
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);

    /* missing keys */
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0, ", "",
                             "missing key 'front.spring.rate_N_per_mm' (Coil spring rate: a number in N/mm)", 0));
    CHECK(t, edit_fails_with(base, "\"lca_front\":         [  20.0, 380.0, 230.0],", "",
                             "missing key 'front.hardpoints.lca_front' (Lower control arm front inner pivot (body): "
                             "an array of 3 numbers in mm)", 0));
    CHECK(t, edit_fails_with(base, "\"template\": \"MacPhersonStrut\",", "",
                             "missing key 'front.template' (Front suspension template: one of 'MacPhersonStrut', 'DoubleWishbone')", 0));
    CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\",", "",
                             "missing key 'name' (Vehicle name shown in results and reports: a string)", 0));
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        /* a conditional key counts when it belongs to the default variant (an optional chooser absent: index
         * 0); an absent required chooser (front.template) decides nothing, so its keys are not counted */
        const KcVehicleKey *k = &kc_vehicle_keys[i];
        required += k->required && (k->when_key < 0 || (!kc_vehicle_keys[k->when_key].required && (k->when_mask & 1ul)))
                    ? 1 : 0;
    }
    snprintf(msg, sizeof msg, "missing key 'name' (Vehicle name shown in results and reports: a string), and %lu "
             "more required keys are missing", (unsigned long)(required - 1));
    CHECK(t, fails_with("{}", msg, 0));
    CHECK(t, edit_fails_with(base, "\"tyre\": {\"unloaded_radius_mm\": 316.0, \"vertical_rate_N_per_mm\": 220.0, \"longitudinal_rate_N_per_mm\": 150.0, \"lateral_rate_N_per_mm\": 120.0, \"yaw_rate_Nm_per_deg\": 25.0, \"lean_rate_Nm_per_deg\": 40.0},",
                             "", "missing key 'front.tyre.unloaded_radius_mm' (Tyre unloaded radius: a number in mm), "
                             "and 5 more required keys are missing", 0));

    /* unknown keys, with the nearest valid key */
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0, ", "\"rat_N_per_mm\": 28.0, ",
                             "unknown key 'front.spring.rat_N_per_mm' (did you mean 'front.spring.rate_N_per_mm'?)",
                             0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0, ", "\"rate\": 28.0, ",
                             "unknown key 'front.spring.rate' (did you mean 'front.spring.rate_N_per_mm'?)", 0));
    CHECK(t, edit_fails_with(base, "\"toe_deg\": 0.10", "\"teo_deg\": 0.10",
                             "unknown key 'front.wheel.teo_deg' (did you mean 'front.wheel.toe_deg'?)", 0));
    CHECK(t, edit_fails_with(base, "\"spring\": {\"rate_N_per_mm\": 28.0",
                             "\"sprung\": {\"rate_N_per_mm\": 28.0",
                             "unknown key 'front.sprung' (did you mean 'front.spring'?)", 0));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"nmae\": 1, \"name\":",
                             "unknown key 'nmae' (did you mean 'name'?)", 0));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"Mass\": 1, \"name\":",
                             "unknown key 'Mass' (did you mean 'mass'?)", 0));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"spring\": {}, \"name\":",
                             "unknown key 'spring' (did you mean 'front.spring'?)", 0));
    CHECK(t, edit_fails_with(base, "\"lca_front\":", "\"pivot\": [0, 0, 0], \"lca_front\":",
                             "unknown key 'front.hardpoints.pivot' (did you mean 'rear.hardpoints.pivot'?)", 0));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"comment\": \"x\", \"name\":",
                             "unknown key 'comment' (did you mean '", 1));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"a\\nb\": 1, \"name\":", "unknown key 'a\\nb' (did you mean '", 1));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"\": 1, \"name\":", "unknown key '' (did you mean '", 1));
    CHECK(t, edit_fails_with(base, "\"name\":", "\"mass.total_kg\": 1250, \"name\":",
                             "member name 'mass.total_kg' contains '.': write the dotted key as nested objects", 0));
    CHECK(t, edit_fails_with(base, "\"unsprung_mass_kg\": 38.0,", "\"unsprung_mass_kg\": 38.0, \"spring.x\": 1,",
                             "member name 'spring.x' in 'front' contains '.': write the dotted key as nested objects",
                             0));
    CHECK(t, edit_fails_with(base, "\"toe_deg\": 0.10", "\"toe_deg\": 0.10, \"toe_deg_x\": {\"a\": 1}",
                             "unknown key 'front.wheel.toe_deg_x' (did you mean 'front.wheel.toe_deg'?)", 0));
    long_name = (char *)xmalloc(2000);
    memset(long_name, 'q', 1998);
    long_name[0] = '"';
    long_name[1997] = '"';
    long_name[1998] = '\0';
    {
        char *repl = (char *)xmalloc(2100);
        char err[600];
        char *text;
        snprintf(repl, 2100, "%s: 1, \"name\":", long_name);
        text = replace(base, "\"name\":", repl);
        CHECK(t, text != NULL && kc_vehicle_parse(text, strlen(text), "x.json", p, err, sizeof err) == -1 &&
                     strstr(err, "unknown key 'qqqq") != NULL && strstr(err, "...'") != NULL &&
                     strlen(err) < 300);
        free(text);
        free(repl);
    }
    free(long_name);

    /* objects on the way to keys */
    CHECK(t, edit_fails_with(base, "\"anti_roll_bar\": {\"torsional_rate_Nm_per_deg\": 15.0}",
                             "\"anti_roll_bar\": 15.0",
                             "key 'front.anti_roll_bar': expected an object (holding keys such as "
                             "'front.anti_roll_bar.torsional_rate_Nm_per_deg'), got a number", 0));
    CHECK(t, fails_with("[]", "expected a JSON object at the top level, got an array", 0));
    CHECK(t, fails_with("\"x\"", "expected a JSON object at the top level, got a string", 0));

    /* wrong types */
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "\"20, 380, 230\"",
                             "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got a string", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, 380.0]",
                             "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got an array of 2 "
                             "values", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, 380.0, 230.0, 1]",
                             "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got an array of 4 "
                             "values", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[]",
                             "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got an empty "
                             "array", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "{\"x\": 20}",
                             "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got an "
                             "object", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, \"380\", 230.0]",
                             "key 'front.hardpoints.lca_front', component 2 (y): expected a number in "
                             "[-10000, 10000] mm, got a string", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, 380.0, [230.0]]",
                             "key 'front.hardpoints.lca_front', component 3 (z): expected a number in "
                             "[-10000, 10000] mm, got an array of 1 value", 0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": \"28.0\"",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got a string",
                             0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": true",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got a boolean",
                             0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": null",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got null", 0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": {}",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got an object",
                             0));
    CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\"", "\"name\": 5",
                             "key 'name': expected a string, got a number", 0));
    CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\"", "\"name\": [\"a\"]",
                             "key 'name': expected a string, got an array", 0));

    /* out of range (file units, inclusive bounds) */
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": -5",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got -5", 0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 1000.0001",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got 1000.0001",
                             0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 0.09999",
                             "key 'front.spring.rate_N_per_mm': expected a number in [0.1, 1000] N/mm, got 0.09999",
                             0));
    CHECK(t, edit_fails_with(base, "\"total_kg\": 1250.0", "\"total_kg\": 1.25e4",
                             "key 'mass.total_kg': expected a number in [100, 10000] kg, got 1.25e4", 0));
    CHECK(t, edit_fails_with(base, "\"toe_deg\": 0.10", "\"toe_deg\": -5.5",
                             "key 'front.wheel.toe_deg': expected a number in [-5, 5] deg, got -5.5", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, 380.0, 23000.0]",
                             "key 'front.hardpoints.lca_front', component 3 (z): expected a number in "
                             "[-10000, 10000] mm, got 23000.0", 0));
    CHECK(t, edit_loads(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 0.1", p) &&
                 close_to(p->front_spring_rate, 100.0));
    CHECK(t, edit_loads(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 1000", p) &&
                 close_to(p->front_spring_rate, 1e6));
    CHECK(t, edit_loads(base, "\"toe_deg\": 0.10", "\"toe_deg\": -5e0", p) &&
                 close_to(p->front_wheel_toe, -0.087266462599716474));

    /* non-finite numbers (JSON has no NaN/Infinity literals; an overflowing number is infinite) */
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 1e999",
                             "key 'front.spring.rate_N_per_mm': expected a finite number, got 1e999 (beyond the range "
                             "of a double)", 0));
    CHECK(t, edit_fails_with(base, "[  20.0, 380.0, 230.0]", "[20.0, -1e400, 230.0]",
                             "key 'front.hardpoints.lca_front', component 2 (y): expected a finite number, got -1e400 "
                             "(beyond the range of a double)", 0));
    CHECK(t, edit_fails_with(base, "\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": NaN",
                             "JSON syntax error at line 29, column 33: invalid literal 'NaN' (JSON has no NaN or "
                             "Infinity)", 0));

    /* enums */
    CHECK(t, edit_fails_with(base, "\"MacPhersonStrut\"", "\"MultiLink\"",
                             "key 'front.template': expected one of 'MacPhersonStrut', 'DoubleWishbone', got 'MultiLink'", 0));
    CHECK(t, edit_fails_with(base, "\"MacPhersonStrut\"", "\"macphersonstrut\"",
                             "key 'front.template': expected one of 'MacPhersonStrut', 'DoubleWishbone', got 'macphersonstrut'", 0));
    CHECK(t, edit_fails_with(base, "\"MacPhersonStrut\"", "\"MacPhersonStrut \"",
                             "key 'front.template': expected one of 'MacPhersonStrut', 'DoubleWishbone', got 'MacPhersonStrut '", 0));
    CHECK(t, edit_fails_with(base, "\"MacPhersonStrut\"", "0",
                             "key 'front.template': expected one of 'MacPhersonStrut', 'DoubleWishbone', got a number", 0));
    CHECK(t, edit_fails_with(base, "\"TwistBeam\"", "\"Twist\\nBeam\"",
                             "key 'rear.template': expected one of 'TwistBeam', 'MultiLink', 'SolidAxle', got 'Twist\\nBeam'", 0));

    /* strings */
    {
        char *name = (char *)xmalloc(KC_VEHICLE_STRING_CAPACITY + 16);
        char *repl = (char *)xmalloc(KC_VEHICLE_STRING_CAPACITY + 64);
        memset(name, 'n', KC_VEHICLE_STRING_CAPACITY - 1);
        name[KC_VEHICLE_STRING_CAPACITY - 1] = '\0';
        snprintf(repl, KC_VEHICLE_STRING_CAPACITY + 64, "\"name\": \"%s\"", name);
        CHECK(t, edit_loads(base, "\"name\": \"kcrig example compact car\"", repl, p) && strcmp(p->name, name) == 0);
        snprintf(repl, KC_VEHICLE_STRING_CAPACITY + 64, "\"name\": \"%sn\"", name);
        snprintf(msg, sizeof msg, "key 'name': expected a string of at most %d bytes, got %d bytes",
                 KC_VEHICLE_STRING_CAPACITY - 1, KC_VEHICLE_STRING_CAPACITY);
        CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\"", repl, msg, 0));
        free(name);
        free(repl);
    }
    CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\"", "\"name\": \"ab\\u0000c\"",
                             "key 'name': expected a string without NUL characters, got one with \\u0000 at byte 2",
                             0));
    CHECK(t, edit_loads(base, "\"name\": \"kcrig example compact car\"",
                        "\"name\": \"Kompakt \\u00e9\xE2\x82\xAC\"", p) &&
                 strcmp(p->name, "Kompakt \xC3\xA9\xE2\x82\xAC") == 0);
    CHECK(t, edit_loads(base, "\"name\": \"kcrig example compact car\"", "\"name\": \"\"", p) && p->name[0] == '\0');

    /* JSON syntax errors name the file, line and column */
    CHECK(t, edit_fails_with(base, "\"total_kg\": 1250.0,", "\"total_kg\": 1250.0",
                             "JSON syntax error at line 6, column 5: expected ',' or '}' after an object member, "
                             "got '\"' (is a ',' missing?)", 0));
    CHECK(t, edit_fails_with(base, "\"cog_y_mm\": 0.0,", "\"cog_y_mm\": 0.0, \"cog_y_mm\": 1.0,",
                             "JSON syntax error at line 7, column 22: duplicate member name 'cog_y_mm' in an object "
                             "(first given at line 7)", 0));
    CHECK(t, edit_fails_with(base, "\"tyre\": {\"unloaded_radius_mm\": 316.0, \"vertical_rate_N_per_mm\": 220.0, \"longitudinal_rate_N_per_mm\": 150.0, \"lateral_rate_N_per_mm\": 120.0, \"yaw_rate_Nm_per_deg\": 25.0, \"lean_rate_Nm_per_deg\": 40.0},",
                             "\"tyre\": {\"unloaded_radius_mm\": 316.0, \"vertical_rate_N_per_mm\": 220.0, \"longitudinal_rate_N_per_mm\": 150.0, \"lateral_rate_N_per_mm\": 120.0, \"yaw_rate_Nm_per_deg\": 25.0, \"lean_rate_Nm_per_deg\": 40.0,},",
                             "JSON syntax error at line 33, column 203: expected a member name (a string in double "
                             "quotes) after ',', got '}' (trailing commas are not allowed)", 0));
    CHECK(t, fails_with("", "JSON syntax error at line 1, column 1: no JSON value", 1));
    CHECK(t, fails_with("{\"name\": \"x\",\n \"source\": 'y'}", "JSON syntax error at line 2, column 12: ", 1));
    {
        char deep[200];
        size_t k;
        size_t o = 0;
        for (k = 0; k < 40; k++) {
            deep[o++] = '[';
        }
        deep[o++] = '1';
        for (k = 0; k < 40; k++) {
            deep[o++] = ']';
        }
        deep[o] = '\0';
        snprintf(msg, sizeof msg, "\"name\": %s", deep);
        CHECK(t, edit_fails_with(base, "\"name\": \"kcrig example compact car\"", msg,
                                 "JSON syntax error at line 2, column 42: nesting too deep", 1));
    }
    free(p);
}

static void test_arguments_and_files(T *t, const char *base, const char *scratch)
{
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    char err[512];
    char tiny[8];
    char path[1024];
    char *big;
    size_t n = strlen(base);
    /* NULL and small buffers */
    CHECK(t, kc_vehicle_parse(base, n, "compact_car.json", p, NULL, 0) == 0);
    CHECK(t, kc_vehicle_parse("{}", 2, "x.json", p, NULL, 0) == -1);
    CHECK(t, kc_vehicle_parse("{}", 2, "x.json", p, err, 0) == -1);
    CHECK(t, kc_vehicle_parse("{}", 2, "x.json", p, tiny, sizeof tiny) == -1 && strcmp(tiny, "vehicle") == 0);
    CHECK(t, kc_vehicle_parse("{}", 2, NULL, p, err, sizeof err) == -1 &&
                 strncmp(err, "vehicle file '(unnamed)': missing key 'name'", 44) == 0);
    CHECK(t, kc_vehicle_parse(NULL, 5, "x.json", p, err, sizeof err) == -1 && strstr(err, "no text given") != NULL);
    CHECK(t, kc_vehicle_parse(base, n, "x.json", NULL, err, sizeof err) == -1 &&
                 strstr(err, "no output structure") != NULL);
    CHECK(t, kc_vehicle_parse(NULL, 0, "x.json", p, err, sizeof err) == -1 && strstr(err, "no JSON value") != NULL);
    CHECK(t, kc_vehicle_load_file(NULL, p, err, sizeof err) == -1 && strstr(err, "no path given") != NULL);
    CHECK(t, kc_vehicle_load_file("", p, err, sizeof err) == -1 && strstr(err, "no path given") != NULL);
    /* size limit: exactly 1 MiB loads, one byte more does not */
    big = (char *)xmalloc(KC_VEHICLE_MAX_FILE_SIZE + 2);
    memset(big, ' ', KC_VEHICLE_MAX_FILE_SIZE + 1);
    memcpy(big, base, n);
    big[KC_VEHICLE_MAX_FILE_SIZE + 1] = '\0';
    CHECK(t, kc_vehicle_parse(big, KC_VEHICLE_MAX_FILE_SIZE, "big.json", p, err, sizeof err) == 0);
    CHECK(t, kc_vehicle_parse(big, KC_VEHICLE_MAX_FILE_SIZE + 1, "big.json", p, err, sizeof err) == -1 &&
                 strcmp(err, "vehicle file 'big.json': too large (1048577 bytes; a vehicle file may have at most "
                             "1048576 bytes)") == 0);
    /* files */
    snprintf(path, sizeof path, "%s/test_vehicle_file_big.json", scratch);
    write_text(path, big, KC_VEHICLE_MAX_FILE_SIZE + 1);
    CHECK(t, kc_vehicle_load_file(path, p, err, sizeof err) == -1 &&
                 strstr(err, "too large (more than 1048576") != NULL);
    write_text(path, big, KC_VEHICLE_MAX_FILE_SIZE);
    CHECK(t, kc_vehicle_load_file(path, p, err, sizeof err) == 0);
    remove(path);
    free(big);
    snprintf(path, sizeof path, "%s/test_vehicle_file_empty.json", scratch);
    write_text(path, "", 0);
    CHECK(t, kc_vehicle_load_file(path, p, err, sizeof err) == -1 &&
                 strstr(err, "': JSON syntax error at line 1, column 1: no JSON value") != NULL);
    remove(path);
    snprintf(path, sizeof path, "%s/no_such_dir/none.json", scratch);
    CHECK(t, kc_vehicle_load_file(path, p, err, sizeof err) == -1 && strstr(err, "cannot open the file") != NULL &&
                 strstr(err, "none.json") != NULL);
    CHECK(t, kc_vehicle_load_file(scratch, p, err, sizeof err) == -1 &&
                 (strstr(err, "cannot read the file") != NULL || strstr(err, "cannot open the file") != NULL));
    free(p);
}

/* Parse/free cycles on the valid file and on files with errors of each kind (leaks show under ASan). */
static void test_cycles(T *t, const char *base)
{
    static const char *const edits[][2] = {
        {"\"rate_N_per_mm\": 28.0, ", ""},
        {"\"rate_N_per_mm\": 28.0, ", "\"rat_N_per_mm\": 28.0, "},
        {"[  20.0, 380.0, 230.0]", "\"x\""},
        {"\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": -5"},
        {"\"MacPhersonStrut\"", "\"X\""},
        {"\"rate_N_per_mm\": 28.0", "\"rate_N_per_mm\": 1e999"},
        {"\"total_kg\": 1250.0,", "\"total_kg\": 1250.0"},
    };
    char *texts[sizeof edits / sizeof edits[0]];
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    char err[512];
    size_t k;
    int i;
    int ok = 1;
    for (k = 0; k < sizeof edits / sizeof edits[0]; k++) {
        texts[k] = replace(base, edits[k][0], edits[k][1]);
        ok = ok && texts[k] != NULL;
    }
    for (i = 0; i < 1000 && ok; i++) {
        ok = kc_vehicle_parse(base, strlen(base), "compact_car.json", p, err, sizeof err) == 0 &&
             p->front_spring_rate == 28000.0;
        k = (size_t)i % (sizeof edits / sizeof edits[0]);
        ok = ok && kc_vehicle_parse(texts[k], strlen(texts[k]), "compact_car.json", p, err, sizeof err) == -1;
    }
    CHECK(t, ok);
    for (k = 0; k < sizeof edits / sizeof edits[0]; k++) {
        free(texts[k]);
    }
    free(p);
}

static int run_check(int n, char **files)
{
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    char err[1024];
    int i;
    for (i = 0; i < n; i++) {
        if (kc_vehicle_load_file(files[i], p, err, sizeof err) == 0) {
            printf("OK\n");
        } else {
            printf("ERROR %s\n", err);
        }
    }
    free(p);
    return 0;
}

static int run_dump(const char *file)
{
    KcVehicleParams *p = (KcVehicleParams *)xmalloc(sizeof *p);
    char err[1024];
    size_t i;
    if (kc_vehicle_load_file(file, p, err, sizeof err) != 0) {
        printf("ERROR %s\n", err);
        free(p);
        return 1;
    }
    for (i = 0; i < KC_VEHICLE_N_KEYS; i++) {
        const KcVehicleKey *k = &kc_vehicle_keys[i];
        const char *field = (const char *)p + k->offset;
        double v[3];
        int e;
        switch (k->type) {
        case KC_VEHICLE_STRING:
            printf("%s string %s\n", k->key, field);
            break;
        case KC_VEHICLE_NUMBER:
            memcpy(v, field, sizeof(double));
            printf("%s number %.17g\n", k->key, v[0]);
            break;
        case KC_VEHICLE_VEC3:
            memcpy(v, field, sizeof v);
            printf("%s vec3 %.17g %.17g %.17g\n", k->key, v[0], v[1], v[2]);
            break;
        case KC_VEHICLE_ENUM:
            memcpy(&e, field, sizeof e);
            printf("%s enum %d\n", k->key, e);
            break;
        case KC_VEHICLE_CURVE: {
            KcVehicleCurve c;
            int j;
            memcpy(&c, field, sizeof c);
            printf("%s curve %d", k->key, c.n);
            for (j = 0; j < c.n; j++) printf(" %.17g %.17g", c.x[j], c.f[j]);
            printf("\n");
            break;
        }
        }
    }
    free(p);
    return 0;
}

int main(int argc, char **argv)
{
    T t = {0, 0};
    const char *vehicle = argc > 1 ? argv[1] : "vehicles/compact_car.json";
    const char *scratch = argc > 2 ? argv[2] : ".";
    char *base;
    size_t len;
    if (argc > 1 && strcmp(argv[1], "--check") == 0) {
        return run_check(argc - 2, argv + 2);
    }
    if (argc == 3 && strcmp(argv[1], "--dump") == 0) {
        return run_dump(argv[2]);
    }
    base = read_text(vehicle, &len);
    test_compact_car(&t, vehicle);
    test_schema_table(&t);
    test_errors(&t, base);
    test_arguments_and_files(&t, base, scratch);
    test_cycles(&t, base);
    free(base);
    printf("%d passed, %d failed\n", t.passed, t.failed);
    return t.failed == 0 ? 0 : 1;
}
