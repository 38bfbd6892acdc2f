/* steploop.c -- the per-step FMI calls of kcengine's VirtualKCTestRig.run, looped in C.
 *
 * Python fills one KcStepPlan: the FMU's component, the addresses of the FMU's own fmi2SetReal,
 * fmi2SetInteger, fmi2SetBoolean, fmi2DoStep, fmi2GetReal, fmi2GetInteger and fmi2GetBoolean, the
 * time grid (t_k = t0 + k * h, from the index, never accumulated), the input tables and the tables
 * the samples are read into. Step k (t_k -> t_k+1) is:
 *
 *   1. fmi2SetReal of input row k+1; fmi2SetInteger / fmi2SetBoolean of row k+1 only when k+1 is in
 *      the block's list of change samples;
 *   2. fmi2DoStep(t_k, h, fmi2True);
 *   3. the get blocks in plan order, each into row k+1 of its table (kc_read_sample).
 *
 * kc_step_loop does steps first_step .. end_step - 1. A block with no variables is skipped. The loop
 * stops at the first call whose status is worse than fmi2Warning (the report names the step, the call
 * and the block; the caller reports it, or retries a discarded step and resumes at the next one), and
 * after a step in which some call returned fmi2Warning (the step is complete; the caller resumes at
 * the next step), so that the caller sees every step whose calls logged something. Nothing is
 * allocated and the plan is not changed, so one plan serves any number of calls.
 */
#include <stddef.h>

/* The FMI 2.0 types as fmi2TypesPlatform.h and fmi2FunctionTypes.h define them (so a call through
 * these pointers has the type of the FMU's definition). */
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
#define fmi2True 1
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;

typedef fmi2Status fmi2SetRealTYPE(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status fmi2SetIntegerTYPE(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]);
typedef fmi2Status fmi2SetBooleanTYPE(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
typedef fmi2Status fmi2GetRealTYPE(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status fmi2GetIntegerTYPE(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status fmi2GetBooleanTYPE(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
typedef fmi2Status fmi2DoStepTYPE(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

/* The layout kcengine/native/__init__.py mirrors with ctypes; change both and KC_STEPLOOP_ABI. */
#define KC_STEPLOOP_ABI 2 /* 2: kc_scale_runs */

/* kc_step_loop / kc_read_sample return the report's status: an fmi2Status, or this for a plan that
 * cannot be run (a NULL pointer where data is needed, an unknown block kind, a step out of range). */
#define KC_STEPLOOP_BAD_PLAN (-1)

enum { KC_BLOCK_REAL = 0, KC_BLOCK_INTEGER = 1, KC_BLOCK_BOOLEAN = 2 };

/* The call that stopped the loop (KcStepReport.call). */
enum {
    KC_CALL_NONE = 0,
    KC_CALL_SET_REAL = 1,
    KC_CALL_SET_INTEGER = 2,
    KC_CALL_SET_BOOLEAN = 3,
    KC_CALL_DO_STEP = 4,
    KC_CALL_GET = 5 /* fmi2Get<kind> of plan->gets[report->block] */
};

/* n variables set or read with one call; sample k is row k of a C-contiguous table: n doubles
 * (Real) or n ints (Integer, Boolean) at table + k * row_bytes. */
typedef struct {
    int kind;
    size_t n;
    const fmi2ValueReference *vr;
    void *table;
    size_t row_bytes;
} KcBlock;

typedef struct {
    fmi2Component component;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
    double t0;      /* t_k = t0 + k * h */
    double h;
    size_t n_steps; /* steps 0 .. n_steps - 1; the tables have n_steps + 1 rows */
    KcBlock real_in;
    KcBlock int_in;
    const size_t *int_changes; /* samples at which int_in is set, strictly increasing */
    size_t n_int_changes;
    KcBlock bool_in;
    const size_t *bool_changes;
    size_t n_bool_changes;
    const KcBlock *gets; /* read after every step, in this order */
    size_t n_gets;
} KcStepPlan;

typedef struct {
    size_t next_step; /* the first step not completed (the failing step, or n_steps when done) */
    int status;       /* fmi2OK; fmi2Warning (a step warned); the failing call's status; or BAD_PLAN */
    int call;         /* KC_CALL_* of the failing call, KC_CALL_NONE if none failed */
    size_t block;     /* with KC_CALL_GET: the index in plan->gets */
} KcStepReport;

int kc_steploop_abi(void);
/* Steps first_step .. end_step - 1 (end_step is clipped to n_steps): the caller runs a long schedule
 * in chunks to get control back now and then (e.g. to see Ctrl-C). */
int kc_step_loop(const KcStepPlan *plan, size_t first_step, size_t end_step, KcStepReport *report);
/* Only the get blocks of one sample (after the caller completed a step itself, e.g. a retried one);
 * report->next_step is set to `sample`. */
int kc_read_sample(const KcStepPlan *plan, size_t sample, KcStepReport *report);

/* The first entry of the change list (count strictly increasing sample indices) >= sample. */
static size_t first_change_from(const size_t *changes, size_t count, size_t sample) {
    size_t lo = 0;
    size_t hi = count;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (changes[mid] < sample) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    return lo;
}

/* Is `sample` in the change list? `cursor` is the first entry not yet passed; it only moves forward,
 * so a chunk of steps costs one pass over its part of the list. */
static int changes_at(const size_t *changes, size_t count, size_t *cursor, size_t sample) {
    while (*cursor < count && changes[*cursor] < sample) {
        (*cursor)++;
    }
    return *cursor < count && changes[*cursor] == sample;
}

static void *row_of(const KcBlock *block, size_t sample) {
    return (char *)block->table + sample * block->row_bytes;
}

static int set_block(const KcStepPlan *plan, const KcBlock *block, size_t sample) {
    const void *row = row_of(block, sample);
    switch (block->kind) {
    case KC_BLOCK_REAL:
        return plan->set_real(plan->component, block->vr, block->n, (const fmi2Real *)row);
    case KC_BLOCK_INTEGER:
        return plan->set_integer(plan->component, block->vr, block->n, (const fmi2Integer *)row);
    case KC_BLOCK_BOOLEAN:
        return plan->set_boolean(plan->component, block->vr, block->n, (const fmi2Boolean *)row);
    default:
        return fmi2Error;
    }
}

static int get_block(const KcStepPlan *plan, const KcBlock *block, size_t sample) {
    void *row = row_of(block, sample);
    switch (block->kind) {
    case KC_BLOCK_REAL:
        return plan->get_real(plan->component, block->vr, block->n, (fmi2Real *)row);
    case KC_BLOCK_INTEGER:
        return plan->get_integer(plan->component, block->vr, block->n, (fmi2Integer *)row);
    case KC_BLOCK_BOOLEAN:
        return plan->get_boolean(plan->component, block->vr, block->n, (fmi2Boolean *)row);
    default:
        return fmi2Error;
    }
}

static int block_ok(const KcStepPlan *plan, const KcBlock *block) {
    if (block->n == 0) {
        return 1;
    }
    if (!block->vr || !block->table || block->row_bytes == 0) {
        return 0;
    }
    switch (block->kind) {
    case KC_BLOCK_REAL:
        return plan->set_real && plan->get_real;
    case KC_BLOCK_INTEGER:
        return plan->set_integer && plan->get_integer;
    case KC_BLOCK_BOOLEAN:
        return plan->set_boolean && plan->get_boolean;
    default:
        return 0;
    }
}

static int plan_ok(const KcStepPlan *plan) {
    size_t i;
    if (!plan->component || !plan->do_step || (plan->n_gets > 0 && !plan->gets)) {
        return 0;
    }
    if ((plan->n_int_changes > 0 && !plan->int_changes) || (plan->n_bool_changes > 0 && !plan->bool_changes)) {
        return 0;
    }
    if (!block_ok(plan, &plan->real_in) || !block_ok(plan, &plan->int_in) || !block_ok(plan, &plan->bool_in)) {
        return 0;
    }
    for (i = 0; i < plan->n_gets; i++) {
        if (!block_ok(plan, &plan->gets[i])) {
            return 0;
        }
    }
    return 1;
}

static void start_report(KcStepReport *report, size_t step) {
    report->next_step = step;
    report->status = fmi2OK;
    report->call = KC_CALL_NONE;
    report->block = 0;
}

/* Record a call's status; nonzero when the loop must stop (worse than fmi2Warning). */
static int note(KcStepReport *report, int status, int call, size_t block) {
    if (status == fmi2OK) {
        return 0;
    }
    if (status == fmi2Warning) {
        if (report->status == fmi2OK) {
            report->status = fmi2Warning;
        }
        return 0;
    }
    report->status = status;
    report->call = call;
    report->block = block;
    return 1;
}

static int read_gets(const KcStepPlan *plan, size_t sample, KcStepReport *report) {
    size_t i;
    for (i = 0; i < plan->n_gets; i++) {
        const KcBlock *block = &plan->gets[i];
        if (block->n > 0 && note(report, get_block(plan, block, sample), KC_CALL_GET, i)) {
            return 1;
        }
    }
    return 0;
}

int kc_steploop_abi(void) {
    return KC_STEPLOOP_ABI;
}

int kc_read_sample(const KcStepPlan *plan, size_t sample, KcStepReport *report) {
    if (!report) {
        return KC_STEPLOOP_BAD_PLAN;
    }
    start_report(report, sample);
    if (!plan || !plan_ok(plan) || sample > plan->n_steps) {
        report->status = KC_STEPLOOP_BAD_PLAN;
        return report->status;
    }
    read_gets(plan, sample, report);
    return report->status;
}

int kc_step_loop(const KcStepPlan *plan, size_t first_step, size_t end_step, KcStepReport *report) {
    size_t int_cursor;
    size_t bool_cursor;
    size_t k;
    if (!report) {
        return KC_STEPLOOP_BAD_PLAN;
    }
    start_report(report, first_step);
    if (!plan || !plan_ok(plan) || first_step > plan->n_steps || end_step < first_step) {
        report->status = KC_STEPLOOP_BAD_PLAN;
        return report->status;
    }
    if (end_step > plan->n_steps) {
        end_step = plan->n_steps;
    }
    int_cursor = first_change_from(plan->int_changes, plan->n_int_changes, first_step + 1);
    bool_cursor = first_change_from(plan->bool_changes, plan->n_bool_changes, first_step + 1);
    for (k = first_step; k < end_step; k++) {
        const size_t sample = k + 1;
        const double t = plan->t0 + (double)k * plan->h; /* as numpy: -std=c99 implies -ffp-contract=off */
        report->next_step = k;
        if (plan->real_in.n > 0 && note(report, set_block(plan, &plan->real_in, sample), KC_CALL_SET_REAL, 0)) {
            return report->status;
        }
        if (plan->int_in.n > 0 && changes_at(plan->int_changes, plan->n_int_changes, &int_cursor, sample) &&
            note(report, set_block(plan, &plan->int_in, sample), KC_CALL_SET_INTEGER, 0)) {
            return report->status;
        }
        if (plan->bool_in.n > 0 && changes_at(plan->bool_changes, plan->n_bool_changes, &bool_cursor, sample) &&
            note(report, set_block(plan, &plan->bool_in, sample), KC_CALL_SET_BOOLEAN, 0)) {
            return report->status;
        }
        if (note(report, plan->do_step(plan->component, t, plan->h, fmi2True), KC_CALL_DO_STEP, 0)) {
            return report->status;
        }
        if (read_gets(plan, sample, report)) {
            return report->status;
        }
        report->next_step = sample;
        if (report->status == fmi2Warning) {
            return report->status;
        }
    }
    report->next_step = end_step;
    return report->status;
}

/* The result's channels from an output table in one pass: for each row i and each run r,
 * dst[i * dst_row + runs[3r] + c] = src[i * src_row + runs[3r + 1] + c] * scales[runs[3r] + c] for
 * c < runs[3r + 2] (runs: destination column, source column, count; rows in doubles). Python checks
 * the bounds (kcengine.native.scale_runs); numpy's strided slice products cost several times this. */
void kc_scale_runs(const double *src, size_t src_row, double *dst, size_t dst_row, size_t rows,
                   const size_t *runs, size_t n_runs, const double *scales);

void kc_scale_runs(const double *src, size_t src_row, double *dst, size_t dst_row, size_t rows,
                   const size_t *runs, size_t n_runs, const double *scales) {
    for (size_t i = 0; i < rows; i++) {
        const double *in = src + i * src_row;
        double *out = dst + i * dst_row;
        for (size_t r = 0; r < n_runs; r++) {
            const size_t to = runs[3 * r], from = runs[3 * r + 1], count = runs[3 * r + 2];
            for (size_t c = 0; c < count; c++) out[to + c] = in[from + c] * scales[to + c];
        }
    }
}
