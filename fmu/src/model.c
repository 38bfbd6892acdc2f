/* model.c -- the model hooks of model_api.h: vehicle loading, set-up, one equilibrium per step. */
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "geometry_outputs.h"
#include "linalg.h"
#include "vehicle_file.h"

/* Whether m has no arrays yet (a model before initialisation: its counts all zero). */
static int no_room(const KcModel *m)
{
    const KcStorageRoom *r = &m->room;
    return r->nbody == 0 && r->nel == 0 && r->ncurve == 0 && r->ndof == 0;
}

/* The layout of m's block from its counts; 0, or -1 when m has no arrays yet or its counts give none. */
static int layout_of(const KcModel *m, KcStorageLayout *lay)
{
    char msg[160];
    return no_room(m) ? -1 : kc_storage_layout(&m->room, KC_MODEL_HEADER, lay, msg, sizeof msg);
}

size_t kc_model_size(const KcModel *m)
{
    KcStorageLayout lay;
    if (!m || no_room(m)) return KC_MODEL_HEADER;
    return layout_of(m, &lay) == 0 ? lay.total : 0;
}

size_t kc_model_state_size(const KcModel *m)
{
    /* Before initialisation the solver holds nothing (kc_model_initialize clears it). */
    KcStorageLayout lay;
    if (no_room(m)) return KC_MODEL_HEADER;
    if (layout_of(m, &lay) != 0) return 0;
    size_t used = kc_solver_used_values(&m->solver);
    if (used > lay.value_room) used = lay.value_room;
    return lay.values + used * sizeof(double);
}

void kc_model_attach(KcModel *m)
{
    KcStorageLayout lay;
    if (layout_of(m, &lay) == 0) kc_storage_attach((unsigned char *)m, &lay, &m->room, &m->veh.sys, &m->solver, &m->work);
    else kc_storage_detach(&m->veh.sys, &m->solver, &m->work);
}

void kc_model_detach(KcModel *copy) { kc_storage_detach(&copy->veh.sys, &copy->solver, &copy->work); }

KcValues *kc_model_values(KcModel *m) { return &m->v; }

void kc_model_reset(KcModel *m)
{
    /* The shim has zeroed everything but the start values; nothing else to prepare until the
     * vehicle file is known at initialisation. */
    m->initialized = 0;
}

static KcSolverOptions solver_options(const KcModel *m)
{
    KcSolverOptions o;
    o.tol = m->v.real[VR_SOLVER_TOLERANCE];
    o.max_iterations = m->v.integer[VR_SOLVER_MAX_ITERATIONS];
    o.contraction = 0.2;
    return o;
}

static void apply_inputs(KcModel *m)
{
    kc_rig_apply_table(&m->rig, &m->veh, &m->v);
}

#define KC_MAX_SUBSTEPS 100000

/* Steps the communication step h is taken in: 1, or enough for the PI table controller to update at
 * least every ctrl_period when it controls a table DOF (a discrete controller's stability and lag depend
 * on its update period, which the physical rig's controller keeps whatever the data sampling). */
static int control_substeps(const KcModel *m, double h)
{
    static const int mode_vr[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};
    int pi = 0;
    for (int k = 0; k < 3; k++) pi |= kc_table_dof_pi(m->v.integer[mode_vr[k]], m->v.integer[VR_CTRL_KIND]);
    double period = m->v.real[VR_CTRL_PERIOD];
    if (!pi || !(h > period * (1.0 + 1e-9))) return 1;
    double n = ceil(h / period * (1.0 - 1e-12));
    return n > KC_MAX_SUBSTEPS ? -1 : (int)n;
}

/* Real inputs of sub-step i of n on straight lines from the last communication point to `target`. */
static void blend_inputs(KcModel *m, const double *target, int i, int n)
{
    double f = (double)i / n;
    for (int q = 0; q < KC_N_REAL_INPUTS; q++) {
        int k = kc_real_inputs[q];
        m->v.real[k] = i == n ? target[k] : m->prev_real[k] + f * (target[k] - m->prev_real[k]);
    }
}

/* Whether the Real inputs change over this solver step (`step`, each input's change) as they changed over
 * the previous one scaled by the step ratio q: the predictor extrapolates the motion of the previous steps,
 * which foresees this one only then. After a jump of an input (a step in the schedule) the next step, held,
 * would otherwise be predicted to jump again and start Newton twice the jump away from its answer. Per
 * input: the change may differ from q times the last by at most half their sizes (a sampled sine passes,
 * but for the samples at its turning points). */
static int inputs_change_smoothly(const KcModel *m, const double *step, double q)
{
    /* Every input without an early exit, two at a time where SSE2 is there (each lane the scalar test's
     * operations, no fused multiply-add: the same answer); on a smooth sweep every input is looked at anyway. */
    int i = 0, rough = 0;
#if defined(__SSE2__)
    const __m128d sign = _mm_set1_pd(-0.0), half = _mm_set1_pd(0.5), tiny = _mm_set1_pd(1e-300), qq = _mm_set1_pd(q);
    __m128d any = _mm_setzero_pd();
    for (; i + 2 <= KC_N_REAL_INPUTS; i += 2) {
        __m128d now = _mm_loadu_pd(&step[i]), last = _mm_mul_pd(qq, _mm_loadu_pd(&m->last_input_step[i]));
        __m128d diff = _mm_andnot_pd(sign, _mm_sub_pd(now, last));
        __m128d bound = _mm_add_pd(_mm_mul_pd(half, _mm_add_pd(_mm_andnot_pd(sign, now), _mm_andnot_pd(sign, last))), tiny);
        any = _mm_or_pd(any, _mm_cmpgt_pd(diff, bound));
    }
    rough = _mm_movemask_pd(any);
#endif
    for (; i < KC_N_REAL_INPUTS; i++) {
        double now = step[i], last = q * m->last_input_step[i];
        rough |= fabs(now - last) > 0.5 * (fabs(now) + fabs(last)) + 1e-300;
    }
    return !rough;
}

/* Numbers the unknowns for the table modes in m->rig. The storage has room for every table mode (sized with the
 * table's three coordinates free), so this fails only on a model whose counts were damaged: refused, naming them. */
static int number_unknowns(KcModel *m, const KcLog *log, const char *when)
{
    KcSystem *s = &m->veh.sys;
    int mask = kc_rig_free_mask(&m->rig);
    if (kc_sys_number_dofs(s, m->veh.chassis, mask) == 0) return KC_OK;
    kc_log(log, KC_ERROR, "%s: the model needs %d unknowns, more than the %d its storage was sized for", when,
           kc_sys_count_dofs(s, m->veh.chassis, mask), s->dof_room);
    return KC_ERROR;
}

/* Sizes the model's block from the vehicle just assembled in m->veh (its tables grown from mem): a block of the
 * header and the arrays, the header copied, the tables moved in, the old block released. *mp is the new one. */
static int size_storage(KcModel **mp, const KcLog *log, const KcMemory *mem, const char *path)
{
    KcModel *m = *mp;
    KcStorageRoom room = kc_storage_room_of(&m->veh.sys, m->veh.chassis);
    KcStorageLayout lay;
    char msg[256];
    if (kc_storage_layout(&room, KC_MODEL_HEADER, &lay, msg, sizeof msg)) {
        kc_log(log, KC_ERROR, "vehicle file '%s': %s", path, msg);
        kc_sys_release_growing(&m->veh.sys);
        return KC_ERROR;
    }
    KcModel *n = (KcModel *)mem->alloc(1, lay.total);
    if (!n) {
        kc_log(log, KC_ERROR, "vehicle file '%s': out of memory: the model of %d bodies, %d elements and up to %d "
               "unknowns needs %lu bytes", path, room.nbody, room.nel, room.ndof, (unsigned long)lay.total);
        kc_sys_release_growing(&m->veh.sys);
        return KC_ERROR;
    }
    memcpy(n, m, sizeof *m);
    n->room = room;
    kc_storage_attach((unsigned char *)n, &lay, &room, &n->veh.sys, &n->solver, &n->work);
    kc_storage_take(&n->veh.sys, &m->veh.sys);
    mem->release(m);
    *mp = n;
    return KC_OK;
}

static void write_outputs(KcModel *m)
{
    kc_rig_outputs(&m->rig, &m->veh, &m->v);
    if (m->v.boolean[VR_GEOMETRY_OUTPUTS]) kc_geometry_outputs(&m->rig, &m->veh, &m->v);
    m->v.integer[VR_SOLVER_ITERATIONS] = m->solver.iterations;
    m->v.real[VR_SOLVER_RESIDUAL] = m->solver.residual;
}

static int resolve_vehicle_path(const KcModel *m, const char *resource_dir, char *path, size_t len,
                                const KcLog *log)
{
    const char *given = m->v.string[VR_VEHICLE_FILE];
    if (given[0] == '\0') {
        if (resource_dir[0] == '\0') {
            kc_log(log, KC_ERROR, "parameter 'vehicle_file' is empty and the FMU's resource location is unknown: "
                   "expected a path to a vehicle JSON file");
            return -1;
        }
        if ((size_t)snprintf(path, len, "%s/vehicle.json", resource_dir) >= len) {
            kc_log(log, KC_ERROR, "resource path too long");
            return -1;
        }
        return 0;
    }
    if (strncmp(given, "file:", 5) == 0) {
        if (kc_uri_to_path(given, path, len) != 0) {
            kc_log(log, KC_ERROR, "parameter 'vehicle_file': expected a path or a file: URI, got '%s'", given);
            return -1;
        }
        return 0;
    }
    if ((size_t)snprintf(path, len, "%s", given) >= len) {
        kc_log(log, KC_ERROR, "parameter 'vehicle_file': path too long");
        return -1;
    }
    return 0;
}

int kc_model_initialize(KcModel **mp, double t_start, const char *resource_dir, const KcLog *log, const KcMemory *mem)
{
    KcModel *m = *mp;
    char path[KC_STRING_CAPACITY + 64], err[1024];
    m->initialized = 0;
    if (resolve_vehicle_path(m, resource_dir, path, sizeof path, log)) return KC_ERROR;
    if (kc_vehicle_load_file(path, &m->params, err, sizeof err) != 0) {
        kc_log(log, KC_ERROR, "%s", err);
        return KC_ERROR;
    }
    /* The vehicle is assembled into growing tables, then moved into a block sized from it. Until then the
     * model has no arrays (room zero), so that a failure here leaves it as one before initialisation. */
    memset(&m->room, 0, sizeof m->room);
    kc_storage_detach(&m->veh.sys, &m->solver, &m->work);
    if (kc_vehicle_build(&m->veh, &m->params, m->v.boolean[VR_KINEMATIC], mem, err, sizeof err) != 0) {
        kc_log(log, KC_ERROR, "vehicle file '%s': %s", path, err);
        memset(&m->veh, 0, sizeof m->veh);
        return KC_ERROR;
    }
    if (size_storage(mp, log, mem, path) != KC_OK) {
        memset(&m->veh, 0, sizeof m->veh);
        return KC_ERROR;
    }
    m = *mp;
    memset(&m->rig, 0, sizeof m->rig);
    kc_solver_clear(&m->solver);
    m->veh.sys.table = m->veh.chassis;
    KcControl *ctrl = &m->veh.sys.ctrl;
    ctrl->chassis = m->veh.chassis;
    for (int c = 0; c < KC_NCORNER; c++) {
        ctrl->tyre[c] = m->veh.corner[c].tyre;
        ctrl->carrier[c] = m->veh.corner[c].carrier;
        v3_copy(ctrl->wc_local[c], m->veh.corner[c].wc_local);
    }
    m->rig.lever[0] = m->rig.lever[1] = m->rig.lever[2] = 1.0;
    m->rig.ctrl_kind = m->v.integer[VR_CTRL_KIND];
    kc_rig_store_references(&m->rig, &m->veh, 0); /* provisional: pads and control references at design */
    (void)kc_rig_read_inputs(&m->rig, &m->veh, &m->v);
    char when[KC_STRING_CAPACITY + 96];
    snprintf(when, sizeof when, "vehicle file '%s'", path);
    if (number_unknowns(m, log, when) != KC_OK) return KC_ERROR;
    apply_inputs(m);
    KcSolverOptions opt = solver_options(m);
    opt.max_iterations = opt.max_iterations < 200 ? 200 : opt.max_iterations; /* settling from design */
    if (kc_solve(&m->veh.sys, &m->solver, &m->work, &opt, 0, err, sizeof err) != 0) {
        kc_log(log, KC_ERROR, "vehicle file '%s': the vehicle cannot settle to static equilibrium on the rig: %s",
               path, err);
        return KC_ERROR;
    }
    kc_solver_invalidate(&m->solver);
    kc_sys_commit(&m->veh.sys);
    /* Provisional references until coord_system_set rises; a set-up already requested locks now. */
    m->rig.coord_prev = m->v.boolean[VR_COORD_SYSTEM_SET];
    m->rig.ctrl_ref_prev = m->v.boolean[VR_CTRL_REFERENCE_SET];
    kc_rig_store_references(&m->rig, &m->veh, m->rig.coord_prev);
    write_outputs(m);
    kc_log(log, KC_OK, "vehicle '%s' settled: %d unknowns, %d elements, %d iterations", m->params.name,
           m->veh.sys.ndof, m->veh.sys.nel, m->solver.iterations);
    m->time = t_start;
    m->last_step = 0.0;
    memset(m->last_input_step, 0, sizeof m->last_input_step);
    m->initialized = 1;
    memcpy(m->prev_real, m->v.real, sizeof m->prev_real);
    return KC_OK;
}

/* What a step may have changed before it failed, to put back (model_api.h: a failed step leaves the
 * model as it was). */
typedef struct StepUndo {
    KcSysSnapshot *sys;        /* poses and multipliers (in the model's scratch) */
    KcRig rig;                 /* table modes, references, controller state */
    KcSysHistory *history;     /* committed element history: saved only for a step split in sub-steps */
    double last_step;
    double last_input_step[KC_N_REAL_INPUTS];
    const double *target;      /* a split step's end inputs (the sub-steps overwrite v.real), or null */
} StepUndo;

static void undo_step(KcModel *m, const StepUndo *u)
{
    if (u->target) memcpy(m->v.real, u->target, sizeof m->v.real);
    kc_sys_restore(&m->veh.sys, u->sys);
    if (u->history) kc_sys_restore_history(&m->veh.sys, u->history);
    m->last_step = u->last_step;
    memcpy(m->last_input_step, u->last_input_step, sizeof m->last_input_step);
    m->rig = u->rig;
    /* The numbering the step started with, which fitted. */
    (void)kc_sys_number_dofs(&m->veh.sys, m->veh.chassis, kc_rig_free_mask(&m->rig));
    kc_solver_invalidate(&m->solver);
}

int kc_model_do_step(KcModel *m, double t_end, const KcLog *log)
{
    if (!m->initialized) {
        kc_log(log, KC_ERROR, "doStep before initialisation");
        return KC_ERROR;
    }
    StepUndo undo;
    undo.rig = m->rig;
    undo.history = NULL;
    undo.last_step = m->last_step;
    memcpy(undo.last_input_step, m->last_input_step, sizeof undo.last_input_step);
    undo.target = NULL;
    undo.sys = &m->work.undo;
    kc_sys_snapshot(&m->veh.sys, undo.sys);

    /* Set-up: references come from the equilibrium at the start of the step in which
     * coord_system_set rises, so the same step may already switch the table modes. */
    int cs = m->v.boolean[VR_COORD_SYSTEM_SET];
    int event = 0;
    if (cs && !m->rig.coord_prev) { kc_rig_store_references(&m->rig, &m->veh, 1); event = 1; }
    m->rig.coord_prev = cs;
    int crs = m->v.boolean[VR_CTRL_REFERENCE_SET];
    if (crs && !m->rig.ctrl_ref_prev) kc_rig_store_control_references(&m->rig, &m->veh);
    m->rig.ctrl_ref_prev = crs;

    double h = t_end - m->time;
    int n = control_substeps(m, h);
    if (n < 0) {
        kc_log(log, KC_ERROR, "t = %.6g s: a communication step of %.6g s is more than %d table-controller periods "
               "(ctrl_period = %.6g s): take shorter steps or a longer ctrl_period", t_end, h, KC_MAX_SUBSTEPS,
               m->v.real[VR_CTRL_PERIOD]);
        undo_step(m, &undo);
        return KC_ERROR;
    }
    /* Sub-steps commit history as they go: a failure in a later one must undo the earlier ones. */
    double target[KC_N_REAL]; /* a split step's end inputs, while the sub-steps blend towards them */
    if (n > 1) {
        undo.history = &m->work.history;
        kc_sys_save_history(&m->veh.sys, undo.history);
        memcpy(target, m->v.real, sizeof target);
        undo.target = target;
    }
    KcSolverOptions opt = solver_options(m);
    /* The Real inputs at the start of the sub-step: the last communication point's, then (a split step) the last
     * sub-step's, kept at their own entries of a full-size array (only the inputs' entries are read). */
    const double *start = m->prev_real;
    double sub_start[KC_N_REAL];
    double input_step[KC_N_REAL_INPUTS]; /* their change */
    for (int i = 1; i <= n; i++) {
        double hs = h / n;
        if (n > 1) blend_inputs(m, target, i, n);
        for (int q = 0; q < KC_N_REAL_INPUTS; q++) {
            int k = kc_real_inputs[q];
            input_step[q] = m->v.real[k] - start[k];
        }
        if (kc_rig_read_inputs(&m->rig, &m->veh, &m->v)) {
            char when[64];
            snprintf(when, sizeof when, "t = %.6g s: table modes changed", m->time + i * hs);
            if (number_unknowns(m, log, when) != KC_OK) {
                undo_step(m, &undo);
                return KC_ERROR;
            }
            kc_solver_invalidate(&m->solver);
            event = 1;
        }
        kc_rig_pi_update(&m->rig, &m->veh, &m->v, hs);
        kc_sys_set_step(&m->veh.sys, hs);
        apply_inputs(m);
        if (!event && m->last_step > 0.0) {
            if (inputs_change_smoothly(m, input_step, hs / m->last_step))
                kc_solver_predict(&m->veh.sys, &m->solver, hs / m->last_step);
            else
                kc_solver_forget_motion(&m->solver);
        }

        char err[512];
        int rc = kc_solve(&m->veh.sys, &m->solver, &m->work, &opt, undo.sys, err, sizeof err);
        if (rc != 0) {
            undo_step(m, &undo);
            /* Recoverable (fmi2Discard): the model is back at the last good step and the importer may
             * retry from there in smaller steps (FMI 2.0). Both failures depend on the step's size: no
             * convergence, and a singular tangent, which a linkage meets here only at an iterate a
             * too large step threw into a degenerate pose (a linkage singular as built fails to
             * settle at initialisation, fatally). */
            kc_log(log, KC_DISCARD, "t = %.6g s: %s", m->time + i * hs, err);
            return KC_DISCARD;
        }
        kc_sys_commit(&m->veh.sys);
        m->last_step = hs;
        memcpy(m->last_input_step, input_step, sizeof m->last_input_step);
        if (i < n) {
            for (int q = 0; q < KC_N_REAL_INPUTS; q++) sub_start[kc_real_inputs[q]] = m->v.real[kc_real_inputs[q]];
            start = sub_start;
        }
        event = 0;
    }
    if (n > 1) memcpy(m->v.real, target, sizeof target);
    write_outputs(m);
    char news[256];
    if (kc_vehicle_stop_news(&m->veh, news, sizeof news)) kc_log(log, KC_WARNING, "t = %.6g s: %s", t_end, news);
    memcpy(m->prev_real, m->v.real, sizeof m->prev_real); /* prev_real: only the inputs are read */
    m->time = t_end;
    return KC_OK;
}
