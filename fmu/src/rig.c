/* rig.c -- table control modes, set-up references and the rig's measured outputs. */
#include "rig.h"

#include <math.h>
#include <string.h>

#include "linalg.h"

static const int table_input_vr[3] = {VR_TABLE_Z, VR_TABLE_ROLL, VR_TABLE_PITCH};

int kc_rig_free_mask(const KcRig *rig)
{
    int mask = 0;
    for (int k = 0; k < 3; k++)
        if (rig->mode[k] == KC_TABLE_RELEASED) mask |= 1 << k;
    return mask;
}

void kc_rig_apply_table(const KcRig *rig, KcVehicleModel *vm, const KcValues *v)
{
    KcBody *t = &vm->sys.body[vm->chassis];
    for (int k = 0; k < 3; k++)
        if (rig->mode[k] == KC_TABLE_POSITION) t->q[k] = rig->q_ref[k] + v->real[table_input_vr[k]];
    kc_body_table_pose(t);
}

/* Refreshes the result fields of the elements the outputs read (tyres, springs), not all of them. */
static void update_corner_results(KcVehicleModel *vm)
{
    double w[12], g[5];
    for (int c = 0; c < KC_NCORNER; c++) {
        kc_element_eval(&vm->sys.el[vm->corner[c].tyre], vm->sys.body, w, g, 1);
        kc_element_eval(&vm->sys.el[vm->corner[c].spring], vm->sys.body, w, g, 1);
    }
}

/* Floating ground origin: the centre of the four contact points, on the pad plane. */
static void floating_origin(const KcVehicleModel *vm, double o[3])
{
    v3_set(o, 0.0, 0.0, 0.0);
    for (int c = 0; c < KC_NCORNER; c++) v3_axpy(o, 0.25, vm->sys.el[vm->corner[c].tyre].point);
    o[2] = 0.0;
}

/* Vehicle axes at the current state: origin (rig frame) and orientation R_v (columns = axes). */
static void vehicle_axes(const KcRig *rig, const KcVehicleModel *vm, double origin[3], double Rv[9])
{
    const KcBody *t = &vm->sys.body[vm->chassis];
    if (rig->locked) {
        double lt[9];
        kc_body_point(t, rig->origin_body, origin);
        m3_transpose(lt, rig->body_R_lock);
        m3_mul(Rv, t->R, lt);
    } else {
        floating_origin(vm, origin);
        m3_identity(Rv);
    }
}

static void wheel_centre_v(const KcVehicleModel *vm, const double origin[3], const double Rv[9], int c,
                           double out[3])
{
    double d[3];
    v3_sub(d, vm->sys.body[vm->corner[c].carrier].p, origin); /* carriers' reference point is the wheel centre */
    m3_tmul_vec(out, Rv, d);
}

static void carrier_in_v(const KcVehicleModel *vm, const double Rv[9], int c, double out[9])
{
    double rvt[9];
    m3_transpose(rvt, Rv);
    m3_mul(out, rvt, vm->sys.body[vm->corner[c].carrier].R);
}

void kc_rig_store_references(KcRig *rig, KcVehicleModel *vm, int lock)
{
    update_corner_results(vm);
    const KcBody *t = &vm->sys.body[vm->chassis];
    double origin[3], Rv[9], d[3];
    floating_origin(vm, origin);
    m3_identity(Rv);
    v3_sub(d, origin, t->p);
    m3_tmul_vec(rig->origin_body, t->R, d);
    memcpy(rig->body_R_lock, t->R, sizeof rig->body_R_lock);
    v3_copy(rig->ground_origin, origin);
    for (int c = 0; c < KC_NCORNER; c++) {
        wheel_centre_v(vm, origin, Rv, c, rig->wc_ref[c]);
        rig->fz_ref[c] = vm->sys.el[vm->corner[c].tyre].force;
        carrier_in_v(vm, Rv, c, rig->carrier_ref[c]);
    }
    if (lock) {
        for (int k = 0; k < 3; k++) rig->q_ref[k] = t->q[k];
        rig->locked = 1;
    }
}

void kc_rig_outputs(const KcRig *rig, KcVehicleModel *vm, KcValues *v)
{
    update_corner_results(vm);
    double *r = v->real;
    double origin[3], Rv[9], ground[3];
    vehicle_axes(rig, vm, origin, Rv);
    if (rig->locked) v3_copy(ground, rig->ground_origin); else floating_origin(vm, ground);
    const KcBody *t = &vm->sys.body[vm->chassis];

    for (int c = 0; c < KC_NCORNER; c++) {
        const KcCorner *cn = &vm->corner[c];
        double wc[3], a[3], aw[3];
        wheel_centre_v(vm, origin, Rv, c, wc);
        r[VR_FL_WC_X + c] = wc[0] - rig->wc_ref[c][0];
        r[VR_FL_WC_Y + c] = wc[1] - rig->wc_ref[c][1];
        r[VR_FL_WC_Z + c] = wc[2] - rig->wc_ref[c][2];
        r[VR_FL_WC_X_SETUP + c] = rig->wc_ref[c][0];
        r[VR_FL_WC_Y_SETUP + c] = rig->wc_ref[c][1];
        r[VR_FL_WC_Z_SETUP + c] = rig->wc_ref[c][2];
        r[VR_FL_WHEEL_TRAVEL + c] = wc[2] - rig->wc_ref[c][2];

        m3_mul_vec(aw, vm->sys.body[cn->carrier].R, cn->axle_local);
        m3_tmul_vec(a, Rv, aw);
        double steer = cn->side > 0 ? atan2(-a[0], a[1]) : atan2(a[0], -a[1]);
        r[VR_FL_STEER + c] = steer;
        r[VR_FL_TOE + c] = cn->side > 0 ? -steer : steer;
        r[VR_FL_CAMBER + c] = -asin(a[2] > 1.0 ? 1.0 : (a[2] < -1.0 ? -1.0 : a[2]));

        /* Spin: rotation of the carrier since set-up about the axle pointing left (+ = rolling forward). */
        double cur[9], reft[9], dR[9], psi[3], left[3];
        carrier_in_v(vm, Rv, c, cur);
        m3_transpose(reft, rig->carrier_ref[c]);
        m3_mul(dR, cur, reft);
        m3_log(psi, dR);
        v3_scale(left, a, (double)cn->side);
        r[VR_FL_SPIN + c] = v3_dot(psi, left);

        /* Pad on tyre, ground axes (level, so rig-frame components carry over). */
        const KcElement *ty = &vm->sys.el[cn->tyre];
        r[VR_FL_FX + c] = 0.0; /* part 1: the pads float in x, y and yaw, the tyre is vertical only */
        r[VR_FL_FY + c] = 0.0;
        r[VR_FL_FZ + c] = ty->force;
        r[VR_FL_MX + c] = 0.0; /* a vertical force at the contact point has no moment about it */
        r[VR_FL_MY + c] = 0.0;
        r[VR_FL_MZ + c] = 0.0;
        r[VR_FL_FZ_SETUP + c] = rig->fz_ref[c];
        r[VR_FL_CP_X + c] = ty->point[0] - ground[0];
        r[VR_FL_CP_Y + c] = ty->point[1] - ground[1];

        const KcElement *sp = &vm->sys.el[cn->spring];
        r[VR_FL_SPRING_LENGTH + c] = sp->length;
        r[VR_FL_SPRING_FORCE + c] = -sp->force;
    }
    r[VR_BODY_Z] = t->q[0];
    r[VR_BODY_ROLL] = t->q[1];
    r[VR_BODY_PITCH] = t->q[2];
    r[VR_TABLE_POSE_Z] = t->q[0] - rig->q_ref[0];
    r[VR_TABLE_POSE_ROLL] = t->q[1] - rig->q_ref[1];
    r[VR_TABLE_POSE_PITCH] = t->q[2] - rig->q_ref[2];
    r[VR_SETUP_ORIGIN_X] = ground[0];
    r[VR_SETUP_ORIGIN_Y] = ground[1];
    v->boolean[VR_SETUP_LOCKED] = rig->locked;
}
