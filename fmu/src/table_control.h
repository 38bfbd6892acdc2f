/* table_control.h -- the rig table's control matrix: corner errors to table DOFs.
 *
 * Each corner's error is its vertical pad load or its wheel travel against a stored reference
 * (for travel, plus a commanded travel, so that a controlled DOF can move one wheel), scaled
 * (force_scale, travel_scale) so that one set of gains serves both. The error of table DOF k is
 * e_k = sum over corners of M[c][k] * scaled error of c. A controlled DOF is driven to e_k = 0,
 * either by a PI update every ctrl_period, like the physical rig whatever the data sampling (a
 * longer communication step is taken in sub-steps of at most ctrl_period, model.c), or exactly, as
 * an extra equation in the equilibrium solve (ideal). */
#ifndef KC_TABLE_CONTROL_H
#define KC_TABLE_CONTROL_H

#include "body.h"

#define KC_CTRL_CORNERS 4
#define KC_CTRL_ROW_SCALE 1e4 /* residual of an ideal control row: a tolerance of 1e-4 is 1e-8 of a unit */

enum { KC_CTRL_LOAD = 0, KC_CTRL_TRAVEL = 1 };

typedef struct KcControl {
    int ideal[3];                       /* table DOF k is solved with its control equation */
    double M[KC_CTRL_CORNERS][3];       /* control matrix */
    int quantity[KC_CTRL_CORNERS];      /* KC_CTRL_LOAD or KC_CTRL_TRAVEL */
    double ref_load[KC_CTRL_CORNERS];   /* N */
    double ref_travel[KC_CTRL_CORNERS]; /* wheel-centre z in vehicle axes (m) */
    double target_travel[KC_CTRL_CORNERS]; /* commanded wheel travel from the reference (m, + bump) */
    double force_scale, travel_scale;
    int tyre[KC_CTRL_CORNERS];          /* element indices */
    int carrier[KC_CTRL_CORNERS];       /* body indices */
    double wc_local[KC_CTRL_CORNERS][3]; /* each wheel centre in its carrier's axes (KcCorner.wc_local) */
    int chassis;
    double origin_body[3];              /* vehicle axes (rig.h): origin in body axes, body attitude at lock */
    double R_lock[9];
} KcControl;

struct KcSystem;

/* Scaled errors of the four corners at the system's current state. */
void kc_control_corner_errors(const KcControl *c, struct KcSystem *s, double err[KC_CTRL_CORNERS]);
/* Errors of the three table DOFs, e_k = sum_c M[c][k] err_c. */
void kc_control_dof_errors(const KcControl *c, struct KcSystem *s, double e[3]);
/* Wheel-centre z of corner k in vehicle axes (m). */
double kc_control_wheel_z(const KcControl *c, const struct KcSystem *s, int k);

#endif
