/* bushing.h -- compliant connections: 6-DOF bushing, compliant top mount, strut friction. */
#ifndef KC_BUSHING_H
#define KC_BUSHING_H

#include "curve.h"
#include "element_common.h"

/* 6-DOF bushing between point ri of body i and point rj of body j (the same point at design).
 * Translation d = A^T (x_j - x_i) and rotation psi = log(A^T R_j F_j) in the bushing axes A = R_i F_i;
 * potential sum_k E_k(q_k) over the six components q = (d, psi), with E_k = 0.5 rate_k q_k^2 for a
 * linear axis and the integral of its table for an axis with a force-deflection table (curve.h). The
 * wrench is the exact gradient (the rotation through the inverse left Jacobian of SO(3)), so the
 * bushing is conservative and the compliance matrix it gives is symmetric, also for large rotations
 * about a soft axis and on the nonlinear part of a table. curves: the system's tables (KcElement.curve). The
 * wrench on body i is added only when it has unknowns (kc_body_has_unknowns; else no equation reads it). */
void kc_bushing_eval(KcElement *e, const KcBody *bi, const KcBody *bj, const KcCurve *curves, double w[12],
                     int want_results);
/* Damping (tau > 0): each axis adds its local rate * tau * (deflection - deflection at the last accepted
 * step) / step, the Kelvin-Voigt rate term over the communication step. Friction (fric > 0): each axis
 * adds a Dahl force of its deflection from the last accepted step (the strut friction's law below), so
 * loops show rate-independent hysteresis. kc_bushing_commit stores deflections and friction forces. */
void kc_bushing_commit(KcElement *e);
/* Whether the bushing keeps a committed state (damping or friction), i.e. kc_bushing_commit runs. */
static inline int kc_bushing_keeps_history(const KcElement *e)
{
    return e->tau > 0.0 || e->fric[0] > 0.0 || e->fric[1] > 0.0;
}
/* Deflection for the outputs: translation of j's point from i's (world axes, m), torsion about the
 * bushing axis and the magnitude of the tilt (rad), at the last evaluation with results (the accepted
 * state's residual; also what kc_bushing_commit stored). bi: the bushing's body i. */
void kc_bushing_deflection(const KcElement *e, const KcBody *bi, double d_world[3], double *torsion,
                           double *conical);

/* Point rj of body j held near the line of body i (through ri along ai) by a radial rate k. */
void kc_inline_spring_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);

/* Tilt spring (a top mount's conical rate): potential 0.5 k theta^2 with theta the angle between the
 * axis a_i = R_i ai of body i and its design direction a_j = R_j e1 in body j. Its exact gradient is a
 * pure moment k theta / sin(theta) (a_i x a_j) on i, turning a_i back towards a_j, and the opposite on
 * j. Rotation about the axis is free (a top mount's bearing). */
void kc_tilt_spring_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);

/* Dahl friction along the line of body i at point rj of body j: rate-independent, the force
 * follows the slide s from its committed state (slide_n, force_n) as
 *   ds > 0: F = Fc - (Fc - F_n) exp(-sigma ds / Fc);  ds < 0: F = -Fc + (F_n + Fc) exp(sigma ds / Fc)
 * with Fc = e->k (Coulomb level) and sigma = e->w (stick rate), and opposes the slide. */
void kc_friction_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);
/* Commits the slide of the last evaluation with results (the accepted state's residual). */
void kc_friction_commit(KcElement *e);

#endif
