/* element.c -- the dispatcher: element wrenches, constraint rows and commits by kind, and the point load (gravity). */
#include "element.h"

#include "system.h"

#include "joint.h"
#include "linalg.h"
#include "spring.h"
#include "tyre.h"
#include "bushing.h"
#include "steering.h"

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
    kc_element_eval_on(e, s->body, s->curve, w, g, want_results);
}

void kc_element_eval_on(KcElement *e, const KcBody *bodies, const KcCurve *curves, double w[12], double *g,
                        int want_results)
{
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
    case KC_EL_BUSHING: kc_bushing_eval(e, bi, bj, curves, w, want_results); break;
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

