/* steering.c -- column, pinion and power assist on the rack. */
#include "steering.h"

#include <math.h>

#include "element_common.h"
#include "linalg.h"

int kc_rack_drive_rows(const KcElement *e)
{
    return (e->mode == 2 || (e->mode == 0 && !(e->k > 0.0))) ? 1 : 0;
}

double kc_rack_drive_slide(const KcElement *e, const KcBody *bi, const KcBody *bj)
{
    double a[3], xj[3];
    return kc_element_slide(e, bi, bj, a, xj);
}

static double column_torque(const KcElement *e, double s)
{
    if (e->mode == 1) return e->input[1];
    if (e->mode == 0 && e->k > 0.0) return e->k * (e->input[0] - s / e->L0);
    return 0.0;
}

static double assist(const KcElement *e, double torque)
{
    if (!(e->input[2] != 0.0) || !(e->w > 0.0)) return 0.0;
    double x = torque / e->eps;
    double f = e->w * x * fabs(x);
    if (!(e->force_max > 0.0)) return f;
    double u = f / e->force_max, u2 = u * u;
    return f / sqrt(sqrt(1.0 + u2 * u2));
}

double kc_rack_stop_force(const KcElement *e, double s)
{
    const KcStop *st = &e->bump;
    if (!(st->rate > 0.0)) return 0.0;
    return kc_stop_force(-st->length - s, st->rate, st->onset) - kc_stop_force(s - st->length, st->rate, st->onset);
}

int kc_rack_stop_contact(const KcElement *e, double s)
{
    /* A rigid column's target is clamped to the stop exactly: that counts as touching. */
    double touch = e->bump.length * (1.0 - 1e-9);
    if (!(e->bump.rate > 0.0)) return 0;
    return s >= touch ? 1 : (s <= -touch ? -1 : 0);
}

/* Rack travel the handwheel angle asks for: r delta, held to the stops for a rigid column. */
static double angle_target(const KcElement *e)
{
    double s = e->L0 * e->input[0], lim = e->bump.length;
    if (e->bump.rate > 0.0) s = s > lim ? lim : (s < -lim ? -lim : s);
    return s;
}

void kc_rack_drive_results(const KcElement *e, double slide, double *torque, double *assist_force, double *angle)
{
    double t = column_torque(e, slide);
    if (kc_rack_drive_rows(e) && e->mode == 0) t = e->lambda[0] * e->L0; /* rigid column: the reaction */
    if (e->mode == 2) t = 0.0;
    *torque = t;
    *assist_force = (e->mode == 2) ? 0.0 : assist(e, t);
    if (e->mode == 0) *angle = e->input[0];
    else if (e->mode == 1 && e->k > 0.0) *angle = slide / e->L0 + t / e->k;
    else *angle = slide / e->L0;
}

void kc_rack_drive_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g, int want_results)
{
    double xj[3], a[3], F[3];
    double s = kc_rack_drive_slide(e, bi, bj);
    kc_body_point(bj, e->rj, xj);
    m3_mul_vec(a, bi->R, e->ai);
    double f; /* force on the rack along a */
    if (kc_rack_drive_rows(e)) {
        g[0] = (e->mode == 2) ? s - e->input[3] : s - angle_target(e);
        f = e->lambda[0];
    } else {
        double t = column_torque(e, s);
        f = t / e->L0 + assist(e, t) * (e->L0 > 0.0 ? 1.0 : -1.0) + kc_rack_stop_force(e, s);
    }
    v3_scale(F, a, f);
    kc_wrench_add(&w[6], bj->p, xj, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[0], bi->p, xj, F); /* the housing turns with the body: its reaction acts at x_j */
    if (want_results) {
        e->force = f;
        e->length = s;
    }
}
