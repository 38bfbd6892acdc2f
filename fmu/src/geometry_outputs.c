/* geometry_outputs.c -- rigid-body poses for the picture of the car on the rig (see geometry_outputs.h). */
#include "geometry_outputs.h"

#include <string.h>

#include "linalg.h"

/* The bodies by the names the templates give them, each with the first of its six outputs (x, y, z, rx,
 * ry, rz: consecutive value references, as their rows in variables.csv are). The rear carriers' outputs
 * (corner >= 0) pose the corner's carrier where no body has that name: the multi-link's upright, a solid
 * axle's one body for both. */
static const struct {
    const char *name;
    int vr;
    int corner;
} posed[] = {
    {"body", VR_POSE_BODY_X, -1},
    {"upright_FL", VR_POSE_UPRIGHT_FL_X, -1},
    {"upright_FR", VR_POSE_UPRIGHT_FR_X, -1},
    {"trailing_arm_RL", VR_POSE_TRAILING_ARM_RL_X, KC_RL},
    {"trailing_arm_RR", VR_POSE_TRAILING_ARM_RR_X, KC_RR},
    {"lca_FL", VR_POSE_LCA_FL_X, -1},
    {"lca_FR", VR_POSE_LCA_FR_X, -1},
    {"arb_half_FL", VR_POSE_ARB_HALF_FL_X, -1},
    {"arb_half_FR", VR_POSE_ARB_HALF_FR_X, -1},
    {"rack", VR_POSE_RACK_X, -1},
};

/* The body posed by entry k, or -1. */
static int posed_body(const KcVehicleModel *vm, size_t k)
{
    const KcSystem *s = &vm->sys;
    for (int b = 0; b < s->nbody; b++)
        if (strcmp(s->body[b].name, posed[k].name) == 0) return b;
    return posed[k].corner >= 0 ? vm->corner[posed[k].corner].carrier : -1;
}

static void put(double *r, int vr, const double t[3], const double R[9])
{
    double theta[3];
    m3_log(theta, R);
    for (int k = 0; k < 3; k++) {
        r[vr + k] = t[k];
        r[vr + 3 + k] = theta[k];
    }
}

void kc_geometry_outputs(const KcRig *rig, const KcVehicleModel *vm, KcValues *v)
{
    double *r = v->real;
    double origin[3], Rv[9], ground[3], d[3];
    kc_rig_axes(rig, vm, origin, Rv, ground);
    v3_sub(d, origin, ground); /* ground axes are parallel to the rig frame */
    put(r, VR_POSE_VEHICLE_AXES_X, d, Rv);
    const KcSystem *s = &vm->sys;
    for (size_t k = 0; k < sizeof posed / sizeof posed[0]; k++) {
        double t[3] = {0.0, 0.0, 0.0}, R[9];
        m3_identity(R);
        int b = posed_body(vm, k);
        if (b >= 0) {
            const KcBody *body = &s->body[b];
            /* Bodies are built at identity orientation with their reference point at `centre` (design
             * frame), so a design point x sits at R_b (x - centre) + p_b in the rig frame. */
            double Rc[3], w[3];
            m3_tmul(R, Rv, body->R);
            m3_mul_vec(Rc, body->R, body->centre);
            v3_sub(w, body->p, Rc);
            v3_sub(w, w, origin);
            m3_tmul_vec(t, Rv, w);
        }
        put(r, posed[k].vr, t, R);
    }
}
