/* element.c -- dispatch of element wrenches, and the point load (gravity). */
#include "element.h"

#include "system.h"

#include "joint.h"
#include "linalg.h"
#include "spring.h"
#include "tyre.h"
#include "bushing.h"
#include "steering.h"

/* Adds force F applied at world point x to the wrench slot w (force, moment about p). */
void kc_wrench_add(double w[6], const double p[3], const double x[3], const double F[3])
{
    double r[3], m[3];
    v3_sub(r, x, p);
    v3_cross(m, r, F);
    v3_axpy(&w[0], 1.0, F);
    v3_axpy(&w[3], 1.0, m);
}

int kc_element_rows(int kind)
{
    switch (kind) {
    case KC_EL_BALL: return 3;
    case KC_EL_INLINE: return 2;
    case KC_EL_REVOLUTE: return 5;
    case KC_EL_DISTANCE: return 1;
    case KC_EL_PRISMATIC: return 5;
    case KC_EL_RACK_DRIVE: return 1;
    default: return 0;
    }
}

void kc_element_eval(KcElement *e, const KcSystem *s, double w[12], double *g, int want_results)
{
    const KcBody *bodies = s->body;
    double gdummy[5];
    if (!g) g = gdummy;
    for (int i = 0; i < 12; i++) w[i] = 0.0;
    if (e->inactive) {
        /* Disconnected: nothing acts; a joint's rows only pull its multipliers to zero. */
        for (int k = 0; k < e->rows; k++) g[k] = 1e-10 * e->lambda[k];
        if (want_results) v3_set(e->f_i, 0.0, 0.0, 0.0);
        return;
    }
    const KcBody *bi = &bodies[e->bi];
    const KcBody *bj = (e->bj >= 0) ? &bodies[e->bj] : 0;
    switch (e->kind) {
    case KC_EL_BALL: kc_joint_ball(e, bi, bj, w, g); break;
    case KC_EL_INLINE: kc_joint_inline(e, bi, bj, w, g); break;
    case KC_EL_REVOLUTE: kc_joint_revolute(e, bi, bj, w, g); break;
    case KC_EL_DISTANCE:
        kc_joint_distance(e, bi, bj, w, g);
        if (want_results) v3_copy(e->f_i, &w[0]);
        break;
    case KC_EL_SPRING:
        kc_spring_axial(e, bi, bj, w, want_results);
        if (want_results) v3_copy(e->f_i, &w[0]);
        break;
    case KC_EL_TYRE: kc_tyre_eval(e, bi, w, want_results); break;
    case KC_EL_BUSHING: kc_bushing_eval(e, bi, bj, s->curve, w, want_results); break;
    case KC_EL_INLINE_SPRING: kc_inline_spring_eval(e, bi, bj, w, want_results); break;
    case KC_EL_FRICTION: kc_friction_eval(e, bi, bj, w, want_results); break;
    case KC_EL_PRISMATIC: kc_joint_prismatic(e, bi, bj, w, g); break;
    case KC_EL_RACK_DRIVE: kc_rack_drive_eval(e, bi, bj, w, g, want_results); break;
    case KC_EL_TILT_SPRING: kc_tilt_spring_eval(e, bi, bj, w, want_results); break;
    case KC_EL_POINTLOAD:
    case KC_EL_HUBLOAD: {
        double x[3];
        kc_body_point(bi, e->ri, x);
        kc_wrench_add(w, bi->p, x, e->ai);
        if (e->kind == KC_EL_HUBLOAD) v3_axpy(&w[3], 1.0, e->off);
        break;
    }
    default: break;
    }
}

void kc_element_commit(KcElement *e)
{
    if (e->kind == KC_EL_FRICTION) kc_friction_commit(e);
    if (e->kind == KC_EL_BUSHING && kc_bushing_keeps_history(e)) kc_bushing_commit(e);
}

double kc_stop_force(double d, double k, double w)
{
    if (d <= 0.0) return 0.0;
    if (d < w) return 0.5 * k * d * d / w;
    return k * (d - 0.5 * w);
}

double kc_element_slide(const KcElement *e, const KcBody *bi, const KcBody *bj, double a[3], double xj[3])
{
    double xi[3], d[3];
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    m3_mul_vec(a, bi->R, e->ai);
    v3_sub(d, xj, xi);
    return v3_dot(d, a);
}
