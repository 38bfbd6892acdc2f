/* bushing.c -- compliant connections. */
#include "bushing.h"

#include <math.h>
#include <string.h>

#include "element_common.h"
#include "linalg.h"

/* out = J_l^{-T}(psi) v: (I + 1/2 [psi]x + beta [psi]x^2) v; th, s, c: angle of psi, its sine, cosine. */
static void inv_left_jacobian_t(const double psi[3], double th, double s, double c, const double v[3], double out[3])
{
    double th2 = th * th, beta;
    if (th < KC_SMALL_ANGLE) beta = 1.0 / 12.0 + th2 * (1.0 / 720.0 + th2 * (1.0 / 30240.0 + th2 / 1209600.0));
    else beta = (1.0 - 0.5 * th * (1.0 + c) / s) / th2; /* cot(th/2) = (1 + cos th) / sin th */
    double c1[3], c2[3];
    v3_cross(c1, psi, v);
    v3_cross(c2, psi, c1);
    for (int k = 0; k < 3; k++) out[k] = v[k] + 0.5 * c1[k] + beta * c2[k];
}

/* The bushing's axes in the world, R_i frame_i, kept while body i does not turn (most bushings hold an arm to
 * the body, which a held table never turns and which stays put over a step's iterations). */
static const double *axes_i(KcElement *e, const KcBody *bi)
{
    if (!m3_same_bits(e->memo_R, bi->R)) {
        m3_mul(e->axes_i, bi->R, e->frame_i);
        memcpy(e->memo_R, bi->R, sizeof e->memo_R);
    }
    return e->axes_i;
}

/* Deflection of j from i in the bushing axes: translation d and rotation psi = log((R_i F_i)^T R_j F_j); returns
 * its angle, with its sine and cosine. With the same axes in both bodies (F_i = F_j = F: a bushing built with both
 * bodies at design, as kc_add_bushing builds them), (R_i F)^T R_j F = F^T M F with M = R_i^T R_j, and the log of
 * that is F^T log(M) (F a rotation: the axes are right-handed), one 3 x 3 product instead of two. */
static double deflection(KcElement *e, const KcBody *bi, const KcBody *bj, const double **axes, double xj[3],
                         double d[3], double psi[3], double *s, double *c)
{
    double xi[3], dx[3], M[9], th;
    const double *A = *axes = axes_i(e, bi);
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    v3_sub(dx, xj, xi);
    m3_tmul_vec(d, A, dx);
    if (!e->frames) e->frames = m3_same_bits(e->frame_i, e->frame_j) ? 1 : 2; /* the frames stay as built */
    if (e->frames == 1) {
        double w[3];
        m3_tmul(M, bi->R, bj->R);
        th = m3_log_sc(w, M, s, c);
        m3_tmul_vec(psi, e->frame_i, w);
    } else {
        double Bj[9];
        m3_mul(Bj, bj->R, e->frame_j);
        m3_tmul(M, A, Bj);
        th = m3_log_sc(psi, M, s, c);
    }
    return th;
}

/* Dahl friction force (+ opposing an increase of the coordinate) at ds from the committed state
 * (coordinate at the last accepted step, force f_n there); Coulomb level fc, stick rate sigma. */
void kc_tilt_spring_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double ai[3], aj[3], n[3];
    m3_mul_vec(ai, bi->R, e->ai);
    m3_mul_vec(aj, bj->R, e->e1);
    v3_cross(n, ai, aj); /* |n| = sin(theta): turning i about n brings a_i towards a_j */
    double s = v3_norm(n), c = v3_dot(ai, aj), th, f; /* f = theta / sin(theta) */
    if (s < KC_ASIN_SERIES_MAX && c > 0.0) {
        f = kc_asin_ratio(s);
        th = s * f;
    } else {
        th = atan2(s, c);
        f = th < 1e-4 ? 1.0 + th * th / 6.0 : th / s;
    }
    /* dU/d(rotation of i) = -k theta n / sin(theta): the moment on i is +k f n, on j the opposite. */
    v3_axpy(&w[3], e->k * f, n);
    v3_axpy(&w[9], -e->k * f, n);
    if (want_results) {
        e->force = e->k * th;
        e->length = th;
    }
}

static double dahl(double fc, double sigma, double ds, double f_n)
{
    if (!(fc > 0.0)) return 0.0;
    if (ds >= 0.0) return fc - (fc - f_n) * exp(-sigma * ds / fc);
    return -fc + (f_n + fc) * exp(sigma * ds / fc);
}

void kc_bushing_commit(KcElement *e)
{
    const double *q = e->q_eval; /* the accepted state's, from its residual */
    if (e->fric[0] > 0.0 || e->fric[1] > 0.0) /* else dahl() gives 0 on every axis: a damped bushing's history only */
        for (int k = 0; k < 6; k++) e->fric_n[k] = dahl(e->fric[k / 3], e->fric_rate[k / 3], q[k] - e->hist[k], e->fric_n[k]);
    else
        for (int k = 0; k < 6; k++) e->fric_n[k] = 0.0;
    for (int k = 0; k < 6; k++) e->hist[k] = q[k];
}

void kc_bushing_deflection(const KcElement *e, const KcBody *bi, double d_world[3], double *torsion,
                           double *conical)
{
    double own[9];
    const double *q = e->q_eval, *A = e->axes_i; /* the residual's, while body i is where it was */
    if (!m3_same_bits(e->memo_R, bi->R)) {
        m3_mul(own, bi->R, e->frame_i);
        A = own;
    }
    m3_mul_vec(d_world, A, q);
    *torsion = q[3];
    *conical = sqrt(q[4] * q[4] + q[5] * q[5]);
}

/* Restoring loads of the six axes at deflection q (translations, then rotations, in the bushing axes):
 * the elastic law, the damping term over the step (the local rate times tau / step) and the friction.
 * A table on the radial (tilt) pair acts on the magnitude r of the pair's deflection, energy the
 * integral of f(r), so the force f(r) q_k / r points along the deflection whatever its direction: the
 * bushing stays axisymmetric (applying the table to each axis alone would make a progressive bushing
 * square, stiffer at 45 degrees). Axial and torsional axes, and linear rates, act on each axis alone. */
static void axis_loads(const KcElement *e, const KcCurve *curves, const double q[6], double damp, double out[6])
{
    double rate[6];
    for (int k = 0; k < 6; k++) {
        rate[k] = e->rate[k];
        out[k] = rate[k] * q[k];
    }
    for (int k = 0; k < 6; k += 3) {
        if (e->curve[k] > 0) out[k] = kc_curve_eval(&curves[e->curve[k] - 1], q[k], &rate[k]);
        int a = k + 1, b = k + 2;
        if (e->curve[a] > 0) {
            const KcCurve *c = &curves[e->curve[a] - 1];
            double r = sqrt(q[a] * q[a] + q[b] * q[b]), slope, secant;
            double f = kc_curve_eval(c, r, &slope);
            if (r > 1e-12) secant = f / r;
            else (void)kc_curve_eval(c, 0.0, &secant); /* f(r) / r -> f'(0) */
            out[a] = secant * q[a];
            out[b] = secant * q[b];
            rate[a] = rate[b] = slope;
        }
    }
    if (damp > 0.0)
        for (int k = 0; k < 6; k++) out[k] += damp * rate[k] * (q[k] - e->hist[k]);
    if (e->fric[0] > 0.0 || e->fric[1] > 0.0) /* most bushings have no friction: dahl() would add 0 six times */
        for (int k = 0; k < 6; k++) out[k] += dahl(e->fric[k / 3], e->fric_rate[k / 3], q[k] - e->hist[k], e->fric_n[k]);
}

void kc_bushing_eval(KcElement *e, const KcBody *bi, const KcBody *bj, const KcCurve *curves, double w[12],
                     int want_results)
{
    const double *A;
    double xj[3], d[3], fb[3], F[3], psi[3], tau[3], mt[3], m[3], sa, ca;
    double th = deflection(e, bi, bj, &A, xj, d, psi, &sa, &ca);
    double damp = (e->tau > 0.0 && e->step > 0.0) ? e->tau / e->step : 0.0;
    double q[6] = {d[0], d[1], d[2], psi[0], psi[1], psi[2]}, load[6];
    axis_loads(e, curves, q, damp, load);
    for (int k = 0; k < 3; k++) fb[k] = -load[k];
    m3_mul_vec(F, A, fb); /* on j */
    /* Most bushings hold a part (body j) to the body (i), which a held table leaves without unknowns: then the
     * side of i is not formed (kc_element_eval). */
    const int on_i = kc_body_has_unknowns(bi);
    kc_wrench_add(&w[6], bj->p, xj, F);
    v3_scale(F, F, -1.0);
    if (on_i) kc_wrench_add(&w[0], bi->p, xj, F); /* the axes turn with body i: its force acts at x_j */
    for (int k = 0; k < 3; k++) tau[k] = load[3 + k];
    inv_left_jacobian_t(psi, th, sa, ca, tau, mt);
    m3_mul_vec(m, A, mt);
    v3_axpy(&w[9], -1.0, m);
    if (on_i) v3_axpy(&w[3], 1.0, m);
    if (want_results)
        for (int k = 0; k < 6; k++) e->q_eval[k] = q[k]; /* its results: the outputs and the commit read these */
}

void kc_inline_spring_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double xi[3], xj[3], a[3], d[3], q[3], F[3];
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    m3_mul_vec(a, bi->R, e->ai);
    v3_sub(d, xj, xi);
    double s = v3_dot(d, a);
    v3_axpy(d, -s, a); /* deviation perpendicular to the line */
    v3_copy(q, xi);
    v3_axpy(q, s, a);  /* foot of the point on the line: where body i feels the force (exact gradient) */
    v3_scale(F, d, e->k);
    kc_wrench_add(&w[0], bi->p, q, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[6], bj->p, xj, F);
    if (want_results) {
        e->force = v3_norm(F);
        e->length = v3_norm(d);
    }
}


void kc_friction_eval(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double a[3], xj[3], F[3];
    double s = kc_element_slide(e, bi, bj, a, xj);
    double f = dahl(e->k, e->w, s - e->slide_n, e->force_n);
    v3_scale(F, a, -f); /* on j: against an increase of the slide */
    kc_wrench_add(&w[6], bj->p, xj, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[0], bi->p, xj, F);
    if (want_results) {
        e->force = f;
        e->length = s;
    }
}

void kc_friction_commit(KcElement *e)
{
    /* The accepted state's slide and force, as its residual evaluated them (no second dahl()). */
    e->force_n = e->force;
    e->slide_n = e->length;
}
