/* steering.h -- the steering column, pinion and power assist acting on the rack.
 *
 * The rack slides in its housing (a prismatic joint on the body); s is its travel along the body's
 * y axis and r = e->L0 the rack travel per pinion radian (signed so that + handwheel steers left).
 * Modes (e->mode):
 *   0 handwheel angle: the column (rate k = e->k, N.m/rad) twists by delta - s/r and its torque T
 *     acts on the rack as T/r; with a rigid column (k = 0) the rack follows s = r delta exactly
 *     (a constraint row whose multiplier is the rack force);
 *   1 handwheel torque: T is the input;
 *   2 rack locked: s stays at e->input[3].
 * Power assist (e->input[2] != 0) adds a rack force along T: F_c = F_ref (T / T_ref) |T / T_ref|
 * (F_ref = e->w, T_ref = e->eps), parabolic so that it is smooth through zero, bent over to its limit
 * F_max = e->force_max as F = F_c / (1 + (F_c / F_max)^4)^(1/4) (a relief valve or a motor's limit;
 * smooth and rising, within 0.1 % of the parabola below a third of the limit).
 * Travel stops (e->bump: length = travel from centre either way, rate, onset): past +-length the rack
 * meets a stop whose force kc_stop_force (the bump stops' law) pushes it back. With a rigid column in
 * angle mode the handwheel's travel is held to the stops instead (target clamped to +-length), since a
 * rigid column and a stop cannot both hold. */
#ifndef KC_STEERING_H
#define KC_STEERING_H

#include "element_common.h"

/* Rows the drive needs in its current mode: 1 for a rigid column or a locked rack, else 0. */
int kc_rack_drive_rows(const KcElement *e);
void kc_rack_drive_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g, int want_results);
/* Rack travel (m) of the drive's current state. */
double kc_rack_drive_slide(const KcElement *e, const KcBody *bi, const KcBody *bj);

/* Force of the travel stops on the rack along the slide axis at travel s (N; 0 between the stops). */
double kc_rack_stop_force(const KcElement *e, double s);
/* Which stop the rack is on at travel s: +1 (+ side), -1, or 0 (between them, not touching). */
int kc_rack_stop_contact(const KcElement *e, double s);

/* Results of the drive at the current state: handwheel torque (N.m), assist force (N), handwheel
 * angle (rad). */
void kc_rack_drive_results(const KcElement *e, double slide, double *torque, double *assist, double *angle);

#endif
