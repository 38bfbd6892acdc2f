/* joint.c -- ideal joints. Each constraint g(x) = 0 comes with its exact gradient G, applied as
 * the reaction wrench G^T lambda: point forces at the joint points, couples for axis rows. */
#include "joint.h"

#include "linalg.h"

/* Ball part shared by the ball and revolute joints: g = x_j - x_i; force +lambda on j, -lambda on i. */
static void ball_rows(const KcElement *e, const KcBody *bi, const KcBody *bj, const double lam[3], double w[12],
                      double g[3])
{
    double xi[3], xj[3], local[3], F[3];
    v3_add(local, e->ri, e->off);
    kc_body_point(bi, local, xi);
    kc_body_point(bj, e->rj, xj);
    v3_sub(g, xj, xi);
    kc_wrench_add(&w[6], bj->p, xj, lam);
    v3_scale(F, lam, -1.0);
    kc_wrench_add(&w[0], bi->p, xi, F);
}

void kc_joint_ball(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g)
{
    ball_rows(e, bi, bj, e->lambda, w, g);
}

void kc_joint_inline(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g)
{
    double xi[3], xj[3], d[3], n1[3], n2[3], F[3];
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    m3_mul_vec(n1, bi->R, e->e1);
    m3_mul_vec(n2, bi->R, e->e2);
    v3_sub(d, xj, xi);
    g[0] = v3_dot(d, n1);
    g[1] = v3_dot(d, n2);
    v3_scale(F, n1, e->lambda[0]);
    v3_axpy(F, e->lambda[1], n2);
    kc_wrench_add(&w[6], bj->p, xj, F);
    v3_scale(F, F, -1.0);
    /* The normals turn with body i, which moves the force's point of action to x_j (exact gradient). */
    kc_wrench_add(&w[0], bi->p, xj, F);
}

void kc_joint_revolute(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g)
{
    ball_rows(e, bi, bj, e->lambda, w, g);
    double a[3], u[3], v[3], c[3];
    m3_mul_vec(a, bi->R, e->ai);
    m3_mul_vec(u, bj->R, e->e1);
    m3_mul_vec(v, bj->R, e->e2);
    g[3] = v3_dot(a, u);
    g[4] = v3_dot(a, v);
    /* d(a.u)/dtheta_i = a x u, d(a.u)/dtheta_j = u x a: a couple. */
    v3_cross(c, a, u);
    v3_axpy(&w[3], e->lambda[3], c);
    v3_axpy(&w[9], -e->lambda[3], c);
    v3_cross(c, a, v);
    v3_axpy(&w[3], e->lambda[4], c);
    v3_axpy(&w[9], -e->lambda[4], c);
}

void kc_joint_distance(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g)
{
    double xi[3], xj[3], local[3], d[3], F[3];
    v3_add(local, e->ri, e->off);
    kc_body_point(bi, local, xi);
    kc_body_point(bj, e->rj, xj);
    v3_sub(d, xj, xi);
    double L = v3_norm(d);
    g[0] = L - e->L0;
    if (L > 0.0) v3_scale(F, d, e->lambda[0] / L); else v3_set(F, 0.0, 0.0, 0.0);
    kc_wrench_add(&w[6], bj->p, xj, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[0], bi->p, xi, F);
}

void kc_joint_prismatic(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g)
{
    /* Rows 0-1: j's point on i's line (as the inline joint, normals e1, e2 in body i). Rows 2-4: no
     * relative rotation: (n1_i . n2_j, n2_i . a_j, a_i . n1_j) = 0 with the frame (a, n1, n2). */
    kc_joint_inline(e, bi, bj, w, g);
    double a_i[3], n1_i[3], n2_i[3], a_j[3], n1_j[3], n2_j[3], c[3];
    m3_mul_vec(a_i, bi->R, e->ai);
    m3_mul_vec(n1_i, bi->R, e->e1);
    m3_mul_vec(n2_i, bi->R, e->e2);
    double fa[3] = {e->frame_j[0], e->frame_j[3], e->frame_j[6]}; /* the same axes in body j: columns */
    double f1[3] = {e->frame_j[1], e->frame_j[4], e->frame_j[7]};
    double f2[3] = {e->frame_j[2], e->frame_j[5], e->frame_j[8]};
    m3_mul_vec(a_j, bj->R, fa);
    m3_mul_vec(n1_j, bj->R, f1);
    m3_mul_vec(n2_j, bj->R, f2);
    const double *pi[3] = {n1_i, n2_i, a_i}, *pj[3] = {n2_j, a_j, n1_j};
    for (int k = 0; k < 3; k++) {
        g[2 + k] = v3_dot(pi[k], pj[k]);
        v3_cross(c, pi[k], pj[k]);
        v3_axpy(&w[3], e->lambda[2 + k], c);
        v3_axpy(&w[9], -e->lambda[2 + k], c);
    }
}
