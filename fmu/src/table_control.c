/* table_control.c -- corner errors and table-DOF errors of the rig's control matrix. */
#include "table_control.h"

#include "linalg.h"
#include "system.h"

double kc_control_wheel_z(const KcControl *c, const KcSystem *s, int k)
{
    const KcBody *t = &s->body[c->chassis];
    double o[3], d[3], rv[9], lt[9], x[3], wc[3];
    kc_body_point(t, c->origin_body, o);
    m3_transpose(lt, c->R_lock);
    m3_mul(rv, t->R, lt);
    kc_body_point(&s->body[c->carrier[k]], c->wc_local[k], wc);
    v3_sub(d, wc, o);
    m3_tmul_vec(x, rv, d);
    return x[2];
}

void kc_control_corner_errors(const KcControl *c, KcSystem *s, double err[KC_CTRL_CORNERS])
{
    double w[12], g[5];
    for (int k = 0; k < KC_CTRL_CORNERS; k++) {
        if (c->quantity[k] == KC_CTRL_TRAVEL) {
            err[k] = (kc_control_wheel_z(c, s, k) - c->ref_travel[k] - c->target_travel[k]) / c->travel_scale;
        } else {
            KcElement *ty = &s->el[c->tyre[k]];
            kc_element_eval(ty, s, w, g, 0);
            err[k] = (w[2] - c->ref_load[k]) / c->force_scale; /* w[2]: vertical pad force on the wheel */
        }
    }
}

void kc_control_dof_errors(const KcControl *c, KcSystem *s, double e[3])
{
    double err[KC_CTRL_CORNERS];
    kc_control_corner_errors(c, s, err);
    for (int j = 0; j < 3; j++) {
        e[j] = 0.0;
        for (int k = 0; k < KC_CTRL_CORNERS; k++) e[j] += c->M[k][j] * err[k];
    }
}
