/* test_storage.c -- storage sized from the assembled model: no fixed cap on bodies, elements or unknowns,
 * out of memory an error with a message, a copy of the storage the same model to the bit (model_storage.h).
 * Built with every model source under AddressSanitizer and UBSan (leak detection on).
 *
 * 1. A chain of N bodies from the ground along x, each link a bushing and an axial spring in parallel or a
 *    prismatic joint and an axial spring, assembled through the template helpers (kc_add_body, kc_add_bushing,
 *    kc_add_prismatic, kc_add_spring: kc_sys_add_body and kc_sys_add_element beneath), with more bodies,
 *    elements and unknowns than the former caps (32, 160, 256). Under an axial end load F the links are
 *    springs in series: body k moves by F * sum_{i <= k} 1 / k_i, the closed form every body is checked
 *    against.
 * 2. A copy of that storage (the structures and the state part of the block, into a new zeroed block,
 *    re-attached) is the same model: the state bytes equal, and a second load step solved on both gives the
 *    same poses, multipliers and iterations to the bit.
 * 3. The example vehicle initialised through an allocator that fails at its k-th request, for every k until
 *    one succeeds: each failure is KC_ERROR with a message naming the memory, nothing leaks; then through
 *    fmi2ExitInitializationMode: fmi2Error and the message through the logger.
 * Prints "storage: N checks, 0 failed".
 *
 *   test_storage RESOURCE_DIR [N] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checks.h"
#include "fmi2Functions.h"
#include "linalg.h"
#include "model_harness.h"
#include "suspension.h"

/* ---- 1 and 2: the chain ---- */

static const double LINK = 0.1;  /* m between bodies */
static const double LOAD = 100.0; /* N along +x on the last body */

typedef struct Chain {
    KcSystem sys;
    KcSolver solver;
    KcSolverWork work;
    unsigned char *block;
    int load;                     /* the end load's element */
    double compliance_sum[4096];  /* sum of 1 / k_i up to body k (closed form of the series) */
} Chain;

static double link_rate(int i, int with_bushing) /* N/m: the spring's, plus the bushing's axial rate */
{
    double spring = 2e5 + 1e4 * (i % 7);
    return with_bushing ? spring + (1e5 + 3e3 * (i % 5)) : spring;
}

static int build_chain(Chain *ch, int n, char *err, size_t len)
{
    memset(ch, 0, sizeof *ch);
    KcSystem *s = &ch->sys;
    s->grow = &test_memory;
    s->fd_step = 1e-6;
    KcBuildContext c = {.sys = s, .chassis = 0, .gravity = 0.0, .kinematic = 0, .err = err, .errlen = len};
    const double origin[3] = {0.0, 0.0, 0.0}, x_axis[3] = {1.0, 0.0, 0.0};
    if (kc_sys_add_body(s, "ground", KC_BODY_FIXED, origin) != 0) return -1;
    double sum = 0.0;
    for (int i = 1; i <= n; i++) {
        char name[KC_NAME_LEN];
        const double xi[3] = {(i - 1) * LINK, 0.0, 0.0}, xj[3] = {i * LINK, 0.0, 0.0};
        const double mid[3] = {(i - 0.5) * LINK, 0.0, 0.0};
        snprintf(name, sizeof name, "link_%d", i);
        int b = kc_add_body(&c, name, xj);
        if (b != i) return -1;
        int with_bushing = i % 2 == 0;
        snprintf(name, sizeof name, "%s_%d", with_bushing ? "bushing" : "slide", i);
        if (with_bushing) {
            KcBushingSpec spec = {{link_rate(i, 1) - link_rate(i, 0), 1e7, 1e5, 1e5}, {NULL, NULL, NULL, NULL}, 0.0,
                                  {0.0, 0.0}, {0.0, 0.0}, "chain.bushing"};
            if (kc_add_bushing(&c, name, i - 1, i, mid, x_axis, &spec) < 0) return -1;
        } else if (kc_add_prismatic(&c, name, i - 1, i, mid, x_axis) < 0) {
            return -1;
        }
        snprintf(name, sizeof name, "spring_%d", i);
        if (kc_add_spring(&c, name, i - 1, i, xi, xj, link_rate(i, 0), LINK, NULL, NULL) < 0) return -1;
        sum += 1.0 / link_rate(i, with_bushing);
        ch->compliance_sum[i] = sum;
    }
    KcElement load;
    memset(&load, 0, sizeof load);
    snprintf(load.name, sizeof load.name, "end_load");
    load.kind = KC_EL_POINTLOAD;
    load.bi = n;
    load.bj = -1;
    v3_set(load.ai, LOAD, 0.0, 0.0);
    ch->load = kc_sys_add_element(s, &load);
    if (ch->load < 0) return -1;
    ch->block = kc_storage_create(s, &ch->solver, &ch->work, -1, &test_memory, err, len);
    if (!ch->block) return -1;
    return kc_sys_number_dofs(s, -1, 0);
}

static int solve(Chain *ch, char *msg, size_t len)
{
    const KcSolverOptions opt = {1e-7, 100, 0.2};
    return kc_solve(&ch->sys, &ch->solver, &ch->work, &opt, NULL, msg, len);
}

/* Largest |x_k - (k L + F sum 1/k_i)| over the chain's bodies (m), and the largest |y|, |z| and rotation. */
static double series_error(const Chain *ch, double load, double *off_axis)
{
    double worst = 0.0, off = 0.0;
    for (int k = 1; k < ch->sys.nbody; k++) {
        const KcBody *b = &ch->sys.body[k];
        worst = fmax(worst, fabs(b->p[0] - (k * LINK + load * ch->compliance_sum[k])));
        off = fmax(off, fmax(fabs(b->p[1]), fabs(b->p[2])));
        off = fmax(off, fmax(fabs(b->R[1]), fmax(fabs(b->R[2]), fabs(b->R[5]))));
    }
    *off_axis = off;
    return worst;
}

/* The state part of the chain's storage (model_storage.h: everything before the packed values, and the used ones). */
static size_t state_bytes(const Chain *ch, KcStorageLayout *lay)
{
    KcStorageRoom room = kc_storage_room_of(&ch->sys, -1);
    char msg[160];
    if (kc_storage_layout(&room, 0, lay, msg, sizeof msg)) return 0;
    return lay->values + kc_solver_used_values(&ch->solver) * sizeof(double);
}

static void chain(int n)
{
    static Chain a, b;
    char msg[512], what[200];
    int rc = build_chain(&a, n, msg, sizeof msg);
    check(rc == 0, "the chain assembles into storage sized from it");
    if (rc != 0) { printf("  %s\n", msg); free(a.block); return; }
    const KcSystem *s = &a.sys;
    printf("chain: %d bodies, %d elements, %d unknowns (former caps 32, 160, 256)\n", s->nbody, s->nel, s->ndof);
    check(s->nbody > 32 && s->nel > 160 && s->ndof > 256, "the chain is beyond every former cap");
    rc = solve(&a, msg, sizeof msg);
    check(rc == 0, "the chain's equilibrium under the end load");
    if (rc != 0) printf("  %s\n", msg);
    double off, err = series_error(&a, LOAD, &off);
    snprintf(what, sizeof what, "springs in series: every body at k L + F sum 1/k_i (worst %.3g m of %.4g m)", err,
             LOAD * a.compliance_sum[n]);
    check(err < 1e-9, what);
    snprintf(what, sizeof what, "springs in series: nothing moves off the axis (worst %.3g)", off);
    check(off < 1e-12, what);

    /* 2. The copy: structures, and the state part of the block into a new zeroed one (no scratch). */
    KcStorageLayout lay;
    size_t bytes = state_bytes(&a, &lay);
    check(bytes > 0 && bytes < lay.total, "the state is a part of the block");
    b = a;
    b.block = (unsigned char *)calloc(1, lay.total);
    if (!b.block) { check(0, "room for the copy"); free(a.block); return; }
    memcpy(b.block, a.block, bytes);
    KcStorageRoom room = kc_storage_room_of(&a.sys, -1);
    kc_storage_attach(b.block, &lay, &room, &b.sys, &b.solver, &b.work);
    check(memcmp(a.block, b.block, bytes) == 0 && b.sys.body != a.sys.body && b.sys.body[n].p[0] == a.sys.body[n].p[0],
          "the copy holds the same state bytes in its own block");
    a.sys.el[a.load].ai[0] = b.sys.el[b.load].ai[0] = 2.0 * LOAD;
    int ra = solve(&a, msg, sizeof msg), rb = solve(&b, msg, sizeof msg);
    int same = ra == 0 && rb == 0 && a.solver.iterations == b.solver.iterations
               && memcmp(a.sys.body, b.sys.body, sizeof(KcBody) * (size_t)n) == 0;
    for (int e = 0; e < a.sys.nel; e++)
        same = same && memcmp(a.sys.el[e].lambda, b.sys.el[e].lambda, sizeof a.sys.el[e].lambda) == 0;
    check(same, "the original and its copy solve a second load step to the same bits");
    err = series_error(&b, 2.0 * LOAD, &off);
    snprintf(what, sizeof what, "the copy at twice the load: on the closed form (worst %.3g m)", err);
    check(err < 1e-9, what);
    free(a.block);
    free(b.block);
}

/* ---- 3: out of memory ---- */

static int budget; /* requests the allocator grants before it fails; < 0: no limit */
static int requests;

static void *failing_alloc(size_t nobj, size_t size)
{
    requests++;
    if (budget == 0) return NULL;
    if (budget > 0) budget--;
    return calloc(nobj, size);
}

static const KcMemory failing = {failing_alloc, free};

static void out_of_memory(const char *resources)
{
    KcLog log = {emit, NULL};
    char what[256];
    int k, failures = 0, named = 0;
    for (k = 0; k < 64; k++) {
        KcModel *m = new_model();
        start_values(m);
        budget = k;
        requests = 0;
        last[0] = '\0';
        int rc = kc_model_initialize(&m, 0.0, resources, &log, &failing);
        free(m);
        if (rc == KC_OK) break;
        failures++;
        named += rc == KC_ERROR && strstr(last, "out of memory") != NULL;
        if (rc != KC_ERROR || strstr(last, "out of memory") == NULL) printf("  request %d refused: rc %d: %s\n", k + 1, rc, last);
        if (k == 0) printf("message: %s\n", last);
    }
    snprintf(what, sizeof what, "each of the %d failing requests of an initialisation is an error naming the memory "
             "(then %d requests granted)", failures, requests);
    check(failures > 2 && named == failures && k < 64, what);
}

static char fmi_error[1024];
static void fmi_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                       fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    size_t used = strlen(fmi_error);
    if (status == fmi2Error && used + 2 < sizeof fmi_error)
        snprintf(fmi_error + used, sizeof fmi_error - used, "%s%s", used ? " | " : "", message);
}

static void out_of_memory_through_fmi(const char *resources)
{
    fmi2CallbackFunctions cb = {fmi_logger, failing_alloc, free, NULL, NULL};
    budget = -1;
    fmi2Component c = fmi2Instantiate("storage", fmi2CoSimulation, KC_MODEL_GUID, resources, &cb, fmi2False, fmi2False);
    check(c != NULL, "instantiated through the host's allocator");
    if (!c) return;
    budget = 1; /* the vehicle's first table grows, then nothing more */
    fmi_error[0] = '\0';
    int ok = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && fmi2EnterInitializationMode(c) == fmi2OK;
    fmi2Status rc = fmi2ExitInitializationMode(c);
    printf("fmi message: %s\n", fmi_error);
    check(ok && rc == fmi2Error && strstr(fmi_error, "out of memory") != NULL,
          "fmi2ExitInitializationMode out of memory: fmi2Error, the message through the logger");
    budget = -1;
    fmi2FreeInstance(c);
}

int main(int argc, char **argv)
{
    if (argc < 2) return 2;
    int n = argc > 2 ? atoi(argv[2]) : 90;
    if (n < 2 || n > 4000) return 2;
    chain(n);
    out_of_memory(argv[1]);
    out_of_memory_through_fmi(argv[1]);
    printf("storage: %d checks, %d failed\n", checks, failed);
    return failed == 0 ? 0 : 1;
}
