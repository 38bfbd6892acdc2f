/* steering.c -- column, pinion and power assist on the rack. */
#include "steering.h"

#include <math.h>

#include "joint.h"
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
    return e->w * x * fabs(x);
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
        g[0] = (e->mode == 2) ? s - e->input[3] : s - e->L0 * e->input[0];
        f = e->lambda[0];
    } else {
        double t = column_torque(e, s);
        f = t / e->L0 + assist(e, t) * (e->L0 > 0.0 ? 1.0 : -1.0);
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
