/* body.c -- body coordinates, pose updates and generalised forces. */
#include "body.h"

#include "linalg.h"

int kc_body_ncoord(const KcBody *b)
{
    switch (b->kind) {
    case KC_BODY_FREE: return 6;
    case KC_BODY_TABLE: return 3;
    default: return 0;
    }
}

void kc_body_table_pose(KcBody *b)
{
    double rx[9], ry[9];
    m3_rot_x(rx, b->q[1]);
    m3_rot_y(ry, b->q[2]);
    m3_mul(b->R, ry, rx);
    v3_copy(b->p, b->centre);
    b->p[2] += b->q[0];
}

void kc_body_move(KcBody *b, int k, double delta)
{
    if (b->kind == KC_BODY_FREE) {
        if (k < 3) {
            b->p[k] += delta;
        } else {
            double th[3] = {0.0, 0.0, 0.0}, e[9];
            th[k - 3] = delta;
            m3_exp(e, th);
            m3_mul(b->R, e, b->R);
        }
    } else if (b->kind == KC_BODY_TABLE) {
        b->q[k] += delta;
        kc_body_table_pose(b);
    }
}

void kc_body_genforce(const KcBody *b, const double F[3], const double M[3], double out[6])
{
    if (b->kind == KC_BODY_FREE) {
        for (int i = 0; i < 3; i++) { out[i] = F[i]; out[3 + i] = M[i]; }
    } else if (b->kind == KC_BODY_TABLE) {
        /* Angular velocity per unit roll rate is Ry(pitch) e_x, the first column of R = Ry Rx;
         * per unit pitch rate it is e_y. Moments are about p, the rotation centre. */
        double roll_axis[3] = {b->R[0], b->R[3], b->R[6]};
        out[0] = F[2];
        out[1] = v3_dot(M, roll_axis);
        out[2] = M[1];
        out[3] = out[4] = out[5] = 0.0;
    } else {
        for (int i = 0; i < 6; i++) out[i] = 0.0;
    }
}

void kc_body_point(const KcBody *b, const double local[3], double world[3])
{
    m3_mul_vec(world, b->R, local);
    v3_add(world, world, b->p);
}

const char *kc_body_coord_name(const KcBody *b, int k)
{
    static const char *free_names[6] = {"force x", "force y", "force z", "moment x", "moment y", "moment z"};
    static const char *table_names[3] = {"bounce force", "roll moment", "pitch moment"};
    if (b->kind == KC_BODY_FREE && k >= 0 && k < 6) return free_names[k];
    if (b->kind == KC_BODY_TABLE && k >= 0 && k < 3) return table_names[k];
    return "?";
}
