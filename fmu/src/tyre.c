/* tyre.c -- stand-still tyre: six-direction spring between wheel and pad. */
#include "tyre.h"

#include <math.h>

#include "element_common.h"
#include "linalg.h"

double kc_tyre_yaw(const double a_out[3], int side)
{
    /* Heading = axle-pointing-left x e_z = (a_y, -a_x, 0) with a = side * a_out. */
    return kc_atan2(-side * a_out[0], side * a_out[1]);
}

double kc_tyre_lean(const double a_out[3], int side)
{
    return kc_asin(side * a_out[2]); /* a wheel leans little: the series, no asin */
}

void kc_tyre_eval(KcElement *e, const KcBody *bi, double w[12], int want_results)
{
    double c[3], a[3], u[3], d[3], cp[3], F[3] = {0.0, 0.0, 0.0}, M[3] = {0.0, 0.0, 0.0};
    kc_body_point(bi, e->ri, c);
    m3_mul_vec(a, bi->R, e->ai);
    /* Lowest point of the wheel plane: d = (-e_z + a_z a) / s, s = sqrt(1 - a_z^2). */
    double az = a[2];
    double s2 = 1.0 - az * az;
    double s = sqrt(s2 > 1e-12 ? s2 : 1e-12), inv_s = 1.0 / s; /* one division: the rest multiply */
    v3_set(u, az * a[0], az * a[1], -1.0 + az * az);
    v3_scale(d, u, inv_s);
    v3_copy(cp, c);
    v3_axpy(cp, e->L0, d);

    /* Forces of the pad on the tyre at the contact point. */
    double pen = e->w - cp[2];
    F[2] = 0.5 * e->rate[2] * (pen + sqrt(pen * pen + e->eps * e->eps));
    int horizontal = e->tyre_mode != 1;
    for (int k = 0; k < 2; k++) {
        if (!horizontal) break;
        F[k] = e->pad_mode[k] ? e->rate[k] * (e->pad_pos[k] - cp[k]) : e->pad_cmd[k];
    }
    if (horizontal && !e->brake_on) {
        /* Brake released: the wheel rolls until the tread carries no force along its heading. */
        double hx = e->side * a[1], hy = -e->side * a[0], hn = sqrt(hx * hx + hy * hy);
        if (hn > 0.0) {
            hx /= hn;
            hy /= hn;
            double fh = F[0] * hx + F[1] * hy;
            F[0] -= fh * hx;
            F[1] -= fh * hy;
        }
    }
    /* Generalised moment of F at cp: (c - p) x F + L0 D^T F, with D = dd/dtheta (cp is not a
     * material point: it stays at the bottom of the wheel as the wheel turns). */
    double r[3], m[3];
    v3_sub(r, c, bi->p);
    v3_cross(m, r, F);
    {
        double g[3] = {a[1], -a[0], 0.0}; /* d(a_z)/dtheta */
        double ta[3];                     /* D^T F = (a.F) g / s - a_z (a x F)... computed term by term */
        double aF = v3_dot(a, F), uF = v3_dot(u, F);
        double axF[3];
        v3_cross(axF, a, F);
        /* d(a_z a)/dtheta = a g^T - a_z [a]x ;  ds/dtheta = -a_z g / s */
        const double c3 = uF * az * inv_s * inv_s * inv_s;
        for (int i = 0; i < 3; i++) ta[i] = (aF * g[i] + az * axF[i]) * inv_s + c3 * g[i];
        v3_axpy(m, e->L0, ta);
    }
    v3_add(M, M, m);
    /* Yaw and lean springs (pure moments). */
    if (horizontal) {
        double rho2 = a[0] * a[0] + a[1] * a[1];
        if (e->tyre_mode == 0) {
            double mz;
            if (e->pad_mode[2]) {
                double dy = kc_tyre_yaw(a, e->side) - e->pad_pos[2];
                if (fabs(dy) > KC_PI) dy = atan2(sin(dy), cos(dy)); /* the short way round */
                mz = -e->rate[5] * dy;
            } else {
                mz = e->pad_cmd[2];
            }
            /* d(yaw)/dtheta = e_z - (a_z / rho^2)(a_x, a_y, 0) */
            const double f = -az * mz / rho2;
            M[0] += f * a[0];
            M[1] += f * a[1];
            M[2] += mz;
        }
        double lean = kc_tyre_lean(a, e->side);
        double ml = -e->rate[3] * (lean - e->lean_ref);
        /* d(lean)/dtheta = side * (a_y, -a_x, 0) / sqrt(1 - a_z^2) */
        const double fl = ml * e->side * inv_s;
        M[0] += fl * a[1];
        M[1] -= fl * a[0];
    }
    v3_axpy(&w[0], 1.0, F);
    v3_axpy(&w[3], 1.0, M);
    if (want_results) {
        double rc[3], mc[3];
        e->force = F[2];
        e->length = pen;
        v3_copy(e->point, cp);
        e->point[2] = e->w;
        /* Pad on tyre about the contact point: moment about p minus the moment of F about p. */
        v3_sub(rc, e->point, bi->p);
        v3_cross(mc, rc, F);
        for (int k = 0; k < 3; k++) { e->wrench_cp[k] = F[k]; e->wrench_cp[3 + k] = M[k] - mc[k]; }
    }
}
