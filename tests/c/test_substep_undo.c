/* test_substep_undo.c -- a communication step the PI table controller splits into sub-steps commits
 * element history (bushing damping and friction, strut friction) after each one; when a later one
 * fails, the model must be left as it was before the step (model_api.h). Run at the model level:
 * PI-controlled roll with constant axle load, then a step whose sub-steps fail part-way (a solver
 * iteration cap of 1 on a steady roll ramp); prints which sub-step failed and "undo: ok" when every
 * committed history value, body pose and the predictor's step size are back.
 *
 *   test_substep_undo RESOURCE_DIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_harness.h"


int main(int argc, char **argv)
{
    if (argc != 2) return 2;
    KcModel *m = new_model();
    if (!m) return 2;
    KcValues *v = start_values(m);
    KcLog log = {emit, NULL};
    if (kc_model_initialize(&m, 0.0, argv[1], &log, &test_memory) != KC_OK) { printf("init failed: %s\n", last); return 1; }
    v = kc_model_values(m);
    KcModel *before = (KcModel *)calloc(1, kc_model_size(m));
    if (!before) return 2;
    /* Roll with constant axle load (bounce and pitch controlled by the PI), 50 ms steps = 5 sub-steps. */
    static const double matrix[4][3] = {{1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {1, 0, 1}};
    for (int c = 0; c < 4; c++) {
        v->real[VR_FL_CTRL_Z + c] = matrix[c][0];
        v->real[VR_FL_CTRL_ROLL + c] = matrix[c][1];
        v->real[VR_FL_CTRL_PITCH + c] = matrix[c][2];
    }
    v->integer[VR_CTRL_KIND] = 0;
    v->boolean[VR_COORD_SYSTEM_SET] = 1;
    v->integer[VR_TABLE_Z_MODE] = 2;
    v->integer[VR_TABLE_ROLL_MODE] = 1;
    v->integer[VR_TABLE_PITCH_MODE] = 2;
    /* 0.1 s steps, 10 controller sub-steps each; a steady roll ramp, so that once the solver is capped at
     * one iteration it fails only part-way through a step (where the ramp's predictor falls short). */
    double t = 0.0, h = 0.1, failed_at = 0.0;
    int rc = KC_OK, s, substep = 0;
    for (s = 1; s <= 100 && rc == KC_OK; s++) {
        memcpy(before, m, kc_model_size(m));
        kc_model_attach(before);
        v->integer[VR_SOLVER_MAX_ITERATIONS] = s > 5 ? 1 : 100;
        v->real[VR_TABLE_ROLL] = 0.004 * s;
        rc = kc_model_do_step(m, t + h, &log);
        if (rc != KC_OK && sscanf(last, "t = %lf", &failed_at) == 1) {
            substep = (int)floor((failed_at - t) / v->real[VR_CTRL_PERIOD] + 0.5);
            if (substep < 2) { /* nothing committed yet: take this step in full and try the next one */
                v->integer[VR_SOLVER_MAX_ITERATIONS] = 100;
                rc = kc_model_do_step(m, t + h, &log);
            }
        }
        if (rc == KC_OK) t += h;
    }
    if (rc == KC_OK || substep == 0) { printf("undo: no step failed\n"); free(m); free(before); return 1; }
    printf("step %d from t = %g s failed in sub-step %d: %s\n", s - 1, t, substep, last);
    if (substep < 2) { printf("undo: the first sub-step failed, nothing was committed to undo\n"); free(m); free(before); return 1; }
    int same = memcmp(m->veh.sys.body, before->veh.sys.body, sizeof(KcBody) * (size_t)m->veh.sys.nbody) == 0
               && m->last_step == before->last_step && m->time == before->time;
    for (int e = 0; e < m->veh.sys.nel; e++) {
        const KcElement *a = &m->veh.sys.el[e], *b = &before->veh.sys.el[e];
        same = same && memcmp(a->hist, b->hist, sizeof a->hist) == 0 && memcmp(a->fric_n, b->fric_n, sizeof a->fric_n) == 0
               && a->slide_n == b->slide_n && a->force_n == b->force_n;
    }
    printf(same ? "undo: ok\n" : "undo: history differs\n");
    free(m);
    free(before);
    return same ? 0 : 1;
}
