/* test_solver_residual.c -- every accepted step's equilibrium, re-measured at the model level.
 *
 * After each kc_model_do_step that the model accepts, the residual of the whole system is evaluated
 * afresh at the accepted state (kc_sys_residual over every unknown, outside the solver) and compared
 * with the tolerance and with what the FMU reports as solver.residual. Prints one line
 *   "accepted A of S steps, above tolerance K, worst W, misreported M"
 * and returns 0 only when K = M = 0 ("misreported": solver.residual differs from the measurement by
 * more than 1 % of the tolerance; the commit after a step re-orthonormalises rotations, a round-off change).
 *
 *   test_solver_residual RESOURCE_DIR VEHICLE_FILE SCENARIO KINEMATIC
 * SCENARIO: "bounce" (+-50 mm table bounce, 4 s period, 1200 steps at 100 Hz), "handwheel" (the
 * handwheel to 20 rad in 100 steps of 0.2 rad, then held), "roll" (+-0.1 rad table roll, 4 s period,
 * 1200 steps). A refused step ends the run (and fails it). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_harness.h"


int main(int argc, char **argv)
{
    if (argc != 5) return 2;
    KcModel *m = new_model();
    if (!m) return 2;
    KcValues *v = start_values(m);
    snprintf(v->string[VR_VEHICLE_FILE], KC_STRING_CAPACITY, "%s", argv[2]);
    v->boolean[VR_KINEMATIC] = atoi(argv[4]) != 0;
    KcLog log = {emit, NULL};
    if (kc_model_initialize(&m, 0.0, argv[1], &log, &test_memory) != KC_OK) { printf("init failed: %s\n", last); return 1; }
    v = kc_model_values(m);
    double *r = (double *)calloc((size_t)m->veh.sys.dof_room, sizeof(double));
    if (!r) return 2;
    const char *scenario = argv[3];
    const int steps = strcmp(scenario, "handwheel") == 0 ? 120 : 1200;
    const double h = 0.01, tol = v->real[VR_SOLVER_TOLERANCE];
    double t = 0.0, worst = 0.0;
    int accepted = 0, above = 0, misreported = 0;
    v->boolean[VR_COORD_SYSTEM_SET] = 1;
    v->integer[VR_TABLE_Z_MODE] = v->integer[VR_TABLE_ROLL_MODE] = v->integer[VR_TABLE_PITCH_MODE] = 1;
    for (int k = 1; k <= steps; k++) {
        double s = sin(2.0 * 3.14159265358979323846 * k * h / 4.0);
        if (strcmp(scenario, "bounce") == 0) v->real[VR_TABLE_Z] = 0.05 * s;
        else if (strcmp(scenario, "roll") == 0) v->real[VR_TABLE_ROLL] = 0.1 * s;
        else v->real[VR_HANDWHEEL_ANGLE] = k < 100 ? 0.2 * k : 20.0;
        if (kc_model_do_step(m, t + h, &log) != KC_OK) { printf("step %d refused: %s\n", k, last); break; }
        t += h;
        accepted++;
        KcSystem *sys = &m->veh.sys;
        kc_sys_residual(sys, r);
        double rn = 0.0;
        for (int i = 0; i < sys->ndof; i++)
            if (!(fabs(r[i]) <= rn)) rn = fabs(r[i]);
        double reported = v->real[VR_SOLVER_RESIDUAL];
        if (!(rn <= tol * (1.0 + 1e-3))) above++; /* the margin: the commit's round-off (see misreported) */
        if (!(rn <= worst)) worst = rn;
        if (!(fabs(reported - rn) <= 1e-2 * tol)) misreported++;
    }
    printf("accepted %d of %d steps, above tolerance %d, worst %.3g (tolerance %.3g), misreported %d\n", accepted,
           steps, above, worst, tol, misreported);
    free(r);
    free(m);
    return above == 0 && misreported == 0 && accepted == steps ? 0 : 1;
}
