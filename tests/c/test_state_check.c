/*
 * test_state_check.c -- damaged FMU states are refused, never stepped out of bounds (fmu/src/state_check.c
 * and the state functions of fmi2_shim.c). Built with every source of fmu/src under AddressSanitizer and UBSan,
 * so that any read or write out of bounds aborts the program.
 *
 *   test_state_check RESOURCE_DIR CASES SEED
 * Settles the example vehicle, sets up, steps with the table bouncing and the handwheel turning, and
 * serializes the state. Then:
 *   1. named damages (an element's body index 100000, a corner's hub element 100000, counts past their
 *      tables, the counts the arrays are laid out by (model_storage.h), a multiplier row past the unknowns, pivots, switches, variable values, the clock, an
 *      unterminated name or string, the header): each is refused by fmi2DeSerializeFMUstate with
 *      fmi2Error and a message, and the same damage in an in-memory state by fmi2SetFMUstate;
 *   2. CASES random damages (bytes, hostile integers anywhere and where the state holds small integers,
 *      the header, the length): each is refused, or restores and steps (with any status).
 * After each case the instance is brought back with the undamaged state. Prints "N passed, M failed".
 */
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

static int errors_logged;
static char last_error[2048];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    if (status == fmi2Error) {
        errors_logged++;
        snprintf(last_error, sizeof last_error, "%s", message);
    }
}

static int passed, failed;

static void expect(int ok, const char *what)
{
    if (ok) {
        passed++;
    } else {
        failed++;
        printf("FAIL: %s (last error: %s)\n", what, last_error);
    }
}

static fmi2Component c;
static unsigned char *pristine; /* serialized undamaged state */
static size_t size, header;     /* its length and the length of the header before the model bytes */
static size_t model_bytes;      /* the model bytes it holds (kc_model_state_size: the used factors only) */
static fmi2FMUstate good;       /* the same, restored */
static double t_state;          /* its time */

static void recover(void)
{
    if (fmi2SetFMUstate(c, good) != fmi2OK) {
        printf("FAIL: the undamaged state does not restore: %s\n", last_error);
        exit(1);
    }
}

/* Restores data[0..n) and, when accepted, steps twice. Returns 1 when refused, 0 when it ran. */
static int try_state(const unsigned char *data, size_t n)
{
    fmi2FMUstate s = NULL;
    int refused = 1;
    if (fmi2DeSerializeFMUstate(c, (const fmi2Byte *)data, n, &s) == fmi2OK) {
        if (fmi2SetFMUstate(c, s) == fmi2OK) {
            double t = t_state;
            refused = 0;
            if (fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t) != fmi2OK || !isfinite(t)) t = t_state;
            (void)fmi2DoStep(c, t, 0.01, fmi2False);
            (void)fmi2DoStep(c, t + 0.01, 0.01, fmi2False);
        }
        fmi2FreeFMUstate(c, &s);
    }
    recover();
    return refused;
}

typedef struct Damage {
    const char *what;
    size_t offset; /* into the model bytes (KcModel) */
    int kind;      /* 0 int, 1 double, 2 fill bytes */
    int value;
    size_t length; /* kind 2 */
} Damage;

#define AT(field) offsetof(KcModel, field)
/* Offset into the model bytes of a place in its arrays (model: the attached copy of those bytes). */
#define IN(place) ((size_t)((const unsigned char *)&(place) - (const unsigned char *)model))

/* The damage applied to the in-memory state fmi2GetFMUstate made: found by its model bytes. */
static void set_state_refuses(const Damage *d)
{
    const unsigned char *model = pristine + header; /* the undamaged model bytes */
    fmi2FMUstate s = NULL;
    unsigned char *base, *m = NULL;
    if (fmi2GetFMUstate(c, &s) != fmi2OK) { expect(0, "fmi2GetFMUstate"); return; }
    base = (unsigned char *)s;
    for (size_t off = 0; off <= 256; off += 8) {
        if (memcmp(base + off, model, 256) == 0) { m = base + off; break; }
    }
    if (!m) { expect(0, "the model bytes in the in-memory state"); fmi2FreeFMUstate(c, &s); return; }
    if (d->kind == 0) memcpy(m + d->offset, &d->value, sizeof d->value);
    if (d->kind == 1) { double nan = NAN; memcpy(m + d->offset, &nan, sizeof nan); }
    if (d->kind == 2) memset(m + d->offset, 'a', d->length);
    errors_logged = 0;
    char what[160];
    snprintf(what, sizeof what, "fmi2SetFMUstate refuses: %s", d->what);
    expect(fmi2SetFMUstate(c, s) == fmi2Error && errors_logged == 1 && strstr(last_error, "damaged") != NULL, what);
    memcpy(m, model, model_bytes); /* undamaged again, so that freeing it is ordinary */
    fmi2FreeFMUstate(c, &s);
    recover();
}

static void named_damages(const KcModel *model)
{
    const KcSystem *s = &model->veh.sys;
    int joint = -1, two = -1;
    for (int e = 0; e < s->nel; e++) {
        if (joint < 0 && s->el[e].rows > 0) joint = e;
        if (two < 0 && s->el[e].bj >= 0) two = e;
    }
    if (joint < 0 || two < 0) { expect(0, "a joint and a two-body element in the model"); return; }
    const KcPackedLU *pk = &model->solver.packed;
    expect(model->solver.lu_valid == 1 && pk->used > 0, "the state holds valid factors");
    const int last = pk->n - 1, last_len = last - pk->ustart[last];
    const KcSolver *sv = &model->solver;
    Damage list[] = {
        {"element bi = 100000", IN(s->el[0].bi), 0, 100000, 0},
        {"element bj = -1 on a two-body element", IN(s->el[two].bj), 0, -1, 0},
        {"element bj = 16", IN(s->el[two].bj), 0, 16, 0},
        {"corner hub = 100000", AT(veh.corner[0].hub), 0, 100000, 0},
        {"corner tyre = 96", AT(veh.corner[2].tyre), 0, 96, 0},
        {"corner carrier = -1", AT(veh.corner[1].carrier), 0, -1, 0},
        {"corner bushing = 95 (past nel)", AT(veh.corner[0].bushing[0]), 0, 95, 0},
        {"steering drive = -1", AT(veh.steering.drive), 0, -1, 0},
        {"steering tie rod = 100000", AT(veh.steering.tie_rod[1]), 0, 100000, 0},
        {"nel = its room + 1", AT(veh.sys.nel), 0, s->el_room + 1, 0},
        {"nbody = 0", AT(veh.sys.nbody), 0, 0, 0},
        {"nbody = its room + 1", AT(veh.sys.nbody), 0, s->body_room + 1, 0},
        {"ndof = its room + 1", AT(veh.sys.ndof), 0, s->dof_room + 1, 0},
        {"ndof = -3", AT(veh.sys.ndof), 0, -3, 0},
        {"ncurve = its room + 1", AT(veh.sys.ncurve), 0, s->curve_room + 1, 0},
        {"room.nbody = -1", AT(room.nbody), 0, -1, 0},
        {"room.nel = nel - 1 (the arrays elsewhere)", AT(room.nel), 0, s->nel - 1, 0},
        {"room.ndof = 2^30", AT(room.ndof), 0, 1 << 30, 0},
        {"room.ndof = 0 (no arrays, initialised)", AT(room.ndof), 0, 0, 0},
        {"table = 16", AT(veh.sys.table), 0, 16, 0},
        {"joint rows = 6", IN(s->el[joint].rows), 0, 6, 0},
        {"joint row0 = 1000", IN(s->el[joint].row0), 0, 1000, 0},
        {"joint row0 = -1", IN(s->el[joint].row0), 0, -1, 0},
        {"njoint = 100000", AT(veh.sys.njoint), 0, 100000, 0},
        {"njoint = 0 (a joint missing from the list)", AT(veh.sys.njoint), 0, 0, 0},
        {"joint list entry = 100000", IN(s->joint[0]), 0, 100000, 0},
        {"joint list entry = -1", IN(s->joint[0]), 0, -1, 0},
        {"element curve = 99", IN(s->el[two].curve[2]), 0, 99, 0},
        {"body dof = 500", IN(s->body[1].dof[0]), 0, 500, 0},
        /* the table has 3 coordinates: a 4th numbered would have the tangent move past them (found by a
         * fuzzer: kc_body_move wrote q[3]) */
        {"table body dof[3] = 0", IN(s->body[s->table].dof[3]), 0, 0, 0},
        /* a body numbering an unknown that names another body or coordinate */
        {"body dof of another unknown", IN(s->body[1].dof[0]), 0, s->body[1].dof[0] >= 0 ? (s->body[1].dof[0] + 1) % s->ndof : 0, 0},
        {"dof_body = 16", IN(s->dof_body[0]), 0, 16, 0},
        {"dof_coord = 7", IN(s->dof_coord[0]), 0, 7, 0},
        {"ctrl tyre = -5", AT(veh.sys.ctrl.tyre[3]), 0, -5, 0},
        {"chassis = 100", AT(veh.chassis), 0, 100, 0},
        {"solver n = its room + 1", AT(solver.n), 0, sv->room + 1, 0},
        {"solver packed n = its room + 1", AT(solver.packed.n), 0, sv->room + 1, 0},
        {"solver pivot = 999", IN(sv->piv[0]), 0, 999, 0},
        {"solver packed lptr = -5", IN(sv->packed.lptr[1]), 0, -5, 0},
        /* The state holds the used packed values only: a count other than the bytes held, or a column past
         * them, would read values the state does not have. */
        {"solver packed used = 100000", AT(solver.packed.used), 0, 100000, 0},
        {"solver packed used one more than held", AT(solver.packed.used), 0, pk->used + 1, 0},
        {"solver packed used one less than held", AT(solver.packed.used), 0, pk->used - 1, 0},
        {"solver packed used = -1", AT(solver.packed.used), 0, -1, 0},
        {"solver lu_valid = 0 (its factors held)", AT(solver.lu_valid), 0, 0, 0},
        {"solver packed column past the values held", IN(sv->packed.uptr[last]), 0,
         pk->used - last_len + 1, 0},
        {"solver solves < 0", AT(solver.solves) + (sizeof(long) - sizeof(int)), 0, -1, 0}, /* the high word */
        {"rig mode = 7", AT(rig.mode[0]), 0, 7, 0},
        {"initialized = 2", AT(initialized), 0, 2, 0},
        {"steering_mode input = 9", AT(v.integer[VR_STEERING_MODE]), 0, 9, 0},
        {"boolean = 2", AT(v.boolean[VR_COORD_SYSTEM_SET]), 0, 2, 0},
        {"table_z input NaN", AT(v.real[VR_TABLE_Z]), 1, 0, 0},
        {"prev_real input NaN", AT(prev_real[VR_TABLE_Z]), 1, 0, 0},
        {"model time NaN", AT(time), 1, 0, 0},
        {"string without NUL", AT(v.string[0]), 2, 0, KC_STRING_CAPACITY},
        {"body name without NUL", IN(s->body[0].name), 2, 0, KC_NAME_LEN},
        {"element name without NUL", IN(s->el[1].name), 2, 0, KC_NAME_LEN},
    };
    unsigned char *blob = malloc(size);
    for (size_t i = 0; i < sizeof list / sizeof list[0]; i++) {
        const Damage *d = &list[i];
        char what[160];
        memcpy(blob, pristine, size);
        unsigned char *m = blob + header + d->offset;
        if (d->kind == 0) memcpy(m, &d->value, sizeof d->value);
        if (d->kind == 1) { double nan = NAN; memcpy(m, &nan, sizeof nan); }
        if (d->kind == 2) memset(m, 'a', d->length);
        fmi2FMUstate st = NULL;
        errors_logged = 0;
        last_error[0] = '\0';
        fmi2Status rc = fmi2DeSerializeFMUstate(c, (const fmi2Byte *)blob, size, &st);
        snprintf(what, sizeof what, "fmi2DeSerializeFMUstate refuses: %s", d->what);
        expect(rc == fmi2Error && st == NULL && errors_logged == 1 && strstr(last_error, "damaged FMU state") != NULL,
               what);
        if (i < 3) printf("message: %s\n", last_error);
        if (st) fmi2FreeFMUstate(c, &st);
        recover();
        set_state_refuses(d);
    }
    /* The header: phase, stop-time flag, times. */
    static const struct { size_t off; int kind; int value; const char *what; } head[] = {
        {56, 0, 3, "header phase 3"}, {60, 0, 2, "header stop flag 2"}, {64, 1, 0, "header time NaN"},
        {80, 1, 0, "header stop time NaN"}, {48, 0, 7, "header model size"}, {0, 0, 0, "header magic"},
        {8, 0, 0x41414141, "header GUID"}};
    for (size_t i = 0; i < sizeof head / sizeof head[0]; i++) {
        memcpy(blob, pristine, size);
        if (head[i].kind == 0) memcpy(blob + head[i].off, &head[i].value, sizeof head[i].value);
        else { double nan = NAN; memcpy(blob + head[i].off, &nan, sizeof nan); }
        errors_logged = 0;
        fmi2FMUstate st = NULL;
        expect(fmi2DeSerializeFMUstate(c, (const fmi2Byte *)blob, size, &st) == fmi2Error && errors_logged == 1,
               head[i].what);
        recover();
    }
    errors_logged = 0;
    fmi2FMUstate st = NULL;
    expect(fmi2DeSerializeFMUstate(c, (const fmi2Byte *)pristine, size - 1, &st) == fmi2Error, "one byte short");
    recover();
    free(blob);
}

static uint64_t rng = 88172645463325252ull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static void random_damages(int cases)
{
    static const int hostile[] = {-1, -2, 0, 1, 2, 3, 5, 6, 7, 15, 16, 17, 31, 32, 33, 95, 96, 97, 127, 128, 129, 159, 160, 161, 255, 256, 257, 4096,
                                  100000, INT_MAX, INT_MIN};
    size_t nh = sizeof hostile / sizeof hostile[0];
    size_t model = size - header;
    size_t *small = malloc(sizeof(size_t) * (model / 4));
    size_t nsmall = 0;
    for (size_t off = 0; off + 4 <= model; off += 4) { /* where the state holds small integers */
        int v;
        memcpy(&v, pristine + header + off, sizeof v);
        if (v >= -1 && v <= 300) small[nsmall++] = off;
    }
    unsigned char *blob = malloc(size + 64);
    int refused = 0, ran = 0;
    for (int k = 0; k < cases; k++) {
        size_t n = size;
        memcpy(blob, pristine, size);
        memset(blob + size, 0, 64);
        switch (k % 5) {
        case 0: /* bytes anywhere in the model */
            for (int j = 1 + (int)(next() % 8); j > 0; j--) blob[header + next() % model] ^= (unsigned char)(1 + next() % 255);
            break;
        case 1: { /* a hostile integer at an aligned place */
            int v = hostile[next() % nh];
            memcpy(blob + header + 4 * (next() % (model / 4)), &v, sizeof v);
            break;
        }
        case 2: { /* a hostile integer where a small one (an index, a count, a switch) stood */
            int v = hostile[next() % nh];
            memcpy(blob + header + small[next() % nsmall], &v, sizeof v);
            break;
        }
        case 3: /* the header */
            blob[next() % header] ^= (unsigned char)(1 + next() % 255);
            break;
        default: /* the length */
            n = size - 64 + next() % 128;
            break;
        }
        if (try_state(blob, n)) refused++;
        else ran++;
    }
    printf("random damages: %d cases, %d refused, %d restored and stepped, 0 crashes\n", cases, refused, ran);
    expect(refused > 0 && ran > 0 && refused + ran == cases, "random damages: some refused, some ran");
    free(blob);
    free(small);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s RESOURCE_DIR CASES SEED\n", argv[0]);
        return 2;
    }
    rng ^= (uint64_t)strtoull(argv[3], NULL, 10) * 0x9E3779B97F4A7C15ull;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    c = fmi2Instantiate("state_check", fmi2CoSimulation, KC_MODEL_GUID, argv[1], &cb, fmi2False, fmi2False);
    if (!c) { printf("FAIL: instantiate\n"); return 1; }
    fmi2ValueReference vb = VR_COORD_SYSTEM_SET, vi[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};
    fmi2ValueReference vin[2] = {VR_TABLE_Z, VR_HANDWHEEL_ANGLE};
    fmi2Boolean on = fmi2True;
    fmi2Integer modes[3] = {1, 1, 1};
    int ok = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && fmi2EnterInitializationMode(c) == fmi2OK
             && fmi2ExitInitializationMode(c) == fmi2OK && fmi2SetBoolean(c, &vb, 1, &on) == fmi2OK
             && fmi2SetInteger(c, vi, 3, modes) == fmi2OK;
    double t = 0.0;
    for (int k = 1; ok && k <= 5; k++) {
        double in[2] = {0.004 * k, 0.02 * k};
        ok = fmi2SetReal(c, vin, 2, in) == fmi2OK && fmi2DoStep(c, t, 0.01, fmi2False) == fmi2OK;
        t += 0.01;
    }
    if (!ok) { printf("FAIL: set-up and steps: %s\n", last_error); return 1; }
    t_state = t;
    fmi2FMUstate s = NULL;
    ok = fmi2GetFMUstate(c, &s) == fmi2OK && fmi2SerializedFMUstateSize(c, s, &size) == fmi2OK;
    pristine = malloc(size);
    ok = ok && fmi2SerializeFMUstate(c, s, (fmi2Byte *)pristine, size) == fmi2OK;
    fmi2FreeFMUstate(c, &s);
    uint64_t held = 0;
    if (ok && size >= 56) memcpy(&held, pristine + 48, sizeof held); /* the header's model size */
    model_bytes = (size_t)held;
    header = size - model_bytes;
    KcModel *head = calloc(1, kc_model_size(NULL)); /* the header, aligned: the block's size from its counts */
    if (!head || model_bytes < kc_model_size(NULL)) { printf("FAIL: the model's header\n"); return 1; }
    memcpy(head, pristine + header, kc_model_size(NULL));
    KcModel *model = calloc(1, kc_model_size(head)); /* an aligned copy of the whole block, attached */
    free(head);
    if (!model) { printf("FAIL: a copy of the model\n"); return 1; }
    memcpy(model, pristine + header, model_bytes);
    kc_model_attach(model);
    expect(model_bytes > sizeof(KcValues) && model_bytes < kc_model_size(model) / 2,
           "the serialized state leaves the solver's scratch and unused factor room out");
    ok = ok && fmi2DeSerializeFMUstate(c, (const fmi2Byte *)pristine, size, &good) == fmi2OK;
    if (!ok) { printf("FAIL: state: %s\n", last_error); return 1; }
    recover();
    expect(fmi2DoStep(c, t, 0.01, fmi2False) == fmi2OK, "the undamaged state steps");
    recover();
    expect(model->initialized == 1 && model->veh.sys.nel > 0, "the state holds the settled model");

    named_damages(model);
    random_damages(atoi(argv[2]));

    fmi2FreeFMUstate(c, &good);
    fmi2FreeInstance(c);
    free(model);
    free(pristine);
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
