/* rig.c -- table control modes, set-up references and the rig's measured outputs. */
#include "rig.h"

#include <math.h>
#include <string.h>

#include "bushing.h"
#include "linalg.h"
#include "tyre.h"
#include "steering.h"

static const int table_input_vr[3] = {VR_TABLE_Z, VR_TABLE_ROLL, VR_TABLE_PITCH};

static const int table_mode_vr[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};

int kc_rig_free_mask(const KcRig *rig)
{
    int mask = 0;
    for (int k = 0; k < 3; k++)
        if (rig->mode[k] == KC_TABLE_RELEASED || (rig->mode[k] == KC_TABLE_CONTROLLED && rig->ctrl_kind == KC_CTRL_IDEAL))
            mask |= 1 << k;
    return mask;
}

void kc_rig_apply_table(const KcRig *rig, KcVehicleModel *vm, const KcValues *v)
{
    KcBody *t = &vm->sys.body[vm->chassis];
    for (int k = 0; k < 3; k++) {
        if (rig->mode[k] == KC_TABLE_POSITION) t->q[k] = rig->q_ref[k] + v->real[table_input_vr[k]];
        else if (kc_table_dof_pi(rig->mode[k], rig->ctrl_kind)) t->q[k] = rig->q_cmd[k];
    }
    kc_body_table_pose(t);
}

int kc_rig_read_inputs(KcRig *rig, KcVehicleModel *vm, const KcValues *v)
{
    int old_mask = kc_rig_free_mask(rig), old_mode[3], old_kind = rig->ctrl_kind;
    for (int k = 0; k < 3; k++) { old_mode[k] = rig->mode[k]; rig->mode[k] = v->integer[table_mode_vr[k]]; }
    rig->ctrl_kind = v->integer[VR_CTRL_KIND];
    KcControl *ctrl = &vm->sys.ctrl;
    for (int k = 0; k < 3; k++) {
        ctrl->ideal[k] = rig->mode[k] == KC_TABLE_CONTROLLED && rig->ctrl_kind == KC_CTRL_IDEAL;
        int now_pi = kc_table_dof_pi(rig->mode[k], rig->ctrl_kind);
        int was_pi = kc_table_dof_pi(old_mode[k], old_kind);
        if (now_pi && !was_pi) {
            /* Bumpless start: the command begins where the table is, the error history now. */
            double e[3];
            kc_control_dof_errors(ctrl, &vm->sys, e);
            rig->q_cmd[k] = vm->sys.body[vm->chassis].q[k];
            rig->e_prev[k] = e[k];
        }
    }
    for (int c = 0; c < KC_NCORNER; c++) {
        ctrl->M[c][0] = v->real[VR_FL_CTRL_Z + c];
        ctrl->M[c][1] = v->real[VR_FL_CTRL_ROLL + c];
        ctrl->M[c][2] = v->real[VR_FL_CTRL_PITCH + c];
        ctrl->quantity[c] = v->integer[VR_FL_CTRL_QUANTITY + c];
        ctrl->target_travel[c] = v->real[VR_FL_CTRL_TRAVEL + c];
        KcElement *ty = &vm->sys.el[vm->corner[c].tyre];
        ty->tyre_mode = v->integer[VR_TYRE_MODE];
        ty->pad_mode[0] = v->integer[VR_FL_PAD_X_MODE + c];
        ty->pad_mode[1] = v->integer[VR_FL_PAD_Y_MODE + c];
        ty->pad_mode[2] = v->integer[VR_FL_PAD_YAW_MODE + c];
        ty->pad_pos[0] = rig->pad_ref[c][0] + v->real[VR_FL_PAD_X + c];
        ty->pad_pos[1] = rig->pad_ref[c][1] + v->real[VR_FL_PAD_Y + c];
        ty->pad_pos[2] = rig->pad_ref[c][2] + v->real[VR_FL_PAD_YAW + c];
        ty->pad_cmd[0] = v->real[VR_FL_PAD_FX + c];
        ty->pad_cmd[1] = v->real[VR_FL_PAD_FY + c];
        ty->pad_cmd[2] = v->real[VR_FL_PAD_MZ + c];
        KcElement *hub = &vm->sys.el[vm->corner[c].hub];
        v3_set(hub->ai, v->real[VR_FL_HUB_FX + c], v->real[VR_FL_HUB_FY + c], v->real[VR_FL_HUB_FZ + c]);
        v3_set(hub->off, v->real[VR_FL_HUB_MX + c], v->real[VR_FL_HUB_MY + c], v->real[VR_FL_HUB_MZ + c]);
    }
    ctrl->force_scale = v->real[VR_CTRL_FORCE_SCALE];
    ctrl->travel_scale = v->real[VR_CTRL_TRAVEL_SCALE];

    /* Steering: mode, inputs, assist; a rack that becomes locked stays where it is. */
    int changed = 0;
    KcSteering *st = &vm->steering;
    KcElement *drive = &vm->sys.el[st->drive];
    int mode = v->integer[VR_STEERING_MODE];
    if (mode == 2 && drive->mode != 2)
        drive->input[3] = kc_rack_drive_slide(drive, &vm->sys.body[drive->bi], &vm->sys.body[drive->bj]);
    drive->mode = mode;
    drive->input[0] = v->real[VR_HANDWHEEL_ANGLE];
    drive->input[1] = v->real[VR_HANDWHEEL_TORQUE];
    drive->input[2] = v->boolean[VR_POWER_ASSIST] ? 1.0 : 0.0;
    int rows = kc_rack_drive_rows(drive);
    if (rows != drive->rows) { drive->rows = rows; changed = 1; }
    /* Switches: anti-roll bar drop links, tie rods, brakes. */
    for (int k = 0; k < 2; k++) {
        KcElement *dl = &vm->sys.el[st->drop_link[k]];
        int off = !v->boolean[VR_ARB_CONNECTED_F];
        if (dl->inactive != off) { dl->inactive = off; changed = 1; }
        KcElement *tr = &vm->sys.el[st->tie_rod[k]];
        int tr_off = !v->boolean[VR_FL_TIE_ROD_CONNECTED + k];
        if (tr->inactive != tr_off) { tr->inactive = tr_off; changed = 1; }
    }
    for (int c = 0; c < KC_NCORNER; c++) vm->sys.el[vm->corner[c].tyre].brake_on = v->boolean[VR_FL_BRAKE_ON + c];
    return changed || kc_rig_free_mask(rig) != old_mask;
}

void kc_rig_pi_update(KcRig *rig, KcVehicleModel *vm, const KcValues *v, double h)
{
    double e[3];
    int any = 0;
    for (int k = 0; k < 3; k++) any |= kc_table_dof_pi(rig->mode[k], rig->ctrl_kind);
    if (!any) return;
    kc_control_dof_errors(&vm->sys.ctrl, &vm->sys, e);
    double kp = v->real[VR_CTRL_KP], ki = v->real[VR_CTRL_KI];
    for (int k = 0; k < 3; k++) {
        if (!kc_table_dof_pi(rig->mode[k], rig->ctrl_kind)) continue;
        /* Velocity form: the command moves by the change of the P part plus the I part's increment. */
        rig->q_cmd[k] += (kp * (e[k] - rig->e_prev[k]) + ki * h * e[k]) / rig->lever[k];
        rig->e_prev[k] = e[k];
    }
}

void kc_rig_store_control_references(KcRig *rig, KcVehicleModel *vm)
{
    (void)rig;
    KcControl *ctrl = &vm->sys.ctrl;
    double w[12], g[5];
    for (int c = 0; c < KC_NCORNER; c++) {
        kc_element_eval(&vm->sys.el[vm->corner[c].tyre], &vm->sys, w, g, 0);
        ctrl->ref_load[c] = w[2];
        ctrl->ref_travel[c] = kc_control_wheel_z(ctrl, &vm->sys, c);
    }
}

/* Refreshes the result fields of the elements the outputs read (tyres, springs), not all of them. */
static void update_corner_results(KcVehicleModel *vm)
{
    double w[12], g[5];
    for (int c = 0; c < KC_NCORNER; c++) {
        kc_element_eval(&vm->sys.el[vm->corner[c].tyre], &vm->sys, w, g, 1);
        kc_element_eval(&vm->sys.el[vm->corner[c].spring], &vm->sys, w, g, 1);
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
    double x[3], d[3];
    kc_body_point(&vm->sys.body[vm->corner[c].carrier], vm->corner[c].wc_local, x);
    v3_sub(d, x, origin);
    m3_tmul_vec(out, Rv, d);
}

static void carrier_in_v(const KcVehicleModel *vm, const double Rv[9], int c, double out[9])
{
    m3_tmul(out, Rv, vm->sys.body[vm->corner[c].carrier].R);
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
    /* Pads: where they are now (a force-controlled pad sits at the contact point plus its spring's give). */
    for (int c = 0; c < KC_NCORNER; c++) {
        const KcElement *ty = &vm->sys.el[vm->corner[c].tyre];
        double a[3];
        m3_mul_vec(a, vm->sys.body[vm->corner[c].carrier].R, vm->corner[c].axle_local);
        for (int k = 0; k < 2; k++)
            rig->pad_ref[c][k] = ty->pad_mode[k] ? ty->pad_pos[k]
                               : ty->point[k] + (ty->rate[k] > 0.0 ? ty->wrench_cp[k] / ty->rate[k] : 0.0);
        rig->pad_ref[c][2] = ty->pad_mode[2] ? ty->pad_pos[2] : kc_tyre_yaw(a, ty->side);
    }
    /* Levers of the table DOFs at the wheels: 1, half the mean track, half the wheelbase. */
    const KcElement *fl = &vm->sys.el[vm->corner[KC_FL].tyre], *fr = &vm->sys.el[vm->corner[KC_FR].tyre];
    const KcElement *rl = &vm->sys.el[vm->corner[KC_RL].tyre], *rr = &vm->sys.el[vm->corner[KC_RR].tyre];
    rig->lever[0] = 1.0;
    rig->lever[1] = 0.25 * ((fl->point[1] - fr->point[1]) + (rl->point[1] - rr->point[1]));
    rig->lever[2] = 0.25 * ((fl->point[0] + fr->point[0]) - (rl->point[0] + rr->point[0]));
    KcControl *ctrl = &vm->sys.ctrl;
    v3_copy(ctrl->origin_body, rig->origin_body);
    memcpy(ctrl->R_lock, rig->body_R_lock, sizeof ctrl->R_lock);
    kc_rig_store_control_references(rig, vm);
    if (lock) {
        for (int k = 0; k < 3; k++) rig->q_ref[k] = t->q[k];
        rig->locked = 1;
    }
}

/* Steering axis outputs of a corner whose axis runs from `ball` up to `top` (world): out = caster, KPI (rad,
 * vehicle axes), scrub radius, trail (m, ground plane, wheel axes); a: the corner's outward axle (world). */
static void axis_outputs(const KcVehicleModel *vm, const double Rv[9], const KcCorner *cn, const double a[3],
                         const double top[3], const double ball[3], double out[4])
{
    double d[3], sw[3], s[3];
    v3_sub(d, top, ball);
    v3_normalize(sw, d);
    m3_tmul_vec(s, Rv, sw);
    double side = (double)cn->side;
    out[0] = kc_atan2(-s[0], s[2]);        /* + = top rearward */
    out[1] = kc_atan2(-side * s[1], s[2]); /* + = top inboard */
    /* Ground intercept (pads at z = 0) against the contact point, along the wheel's heading and inboard. */
    double g[3], f[3], r[3];
    v3_copy(g, ball);
    v3_axpy(g, -ball[2] / sw[2], sw);
    v3_sub(r, g, vm->sys.el[cn->tyre].point);
    v3_set(f, side * a[1], -side * a[0], 0.0); /* (axle pointing left) x z: the wheel's forward direction */
    v3_normalize(f, f);
    out[2] = -side * (-f[1] * r[0] + f[0] * r[1]); /* inboard component: -side * ((z x f) . r) */
    out[3] = f[0] * r[0] + f[1] * r[1];
}

/* Steering axis and strut of a MacPherson corner: out = caster, KPI, scrub radius, trail (axis_outputs) and
 * damper length (m). The axis runs from the lower ball joint to the
 * top mount (of a two-link lower arm from the virtual joint, where the axis meets both link lines:
 * kc_corner_axis_lower_point); with a compliant mount the body's mount point sits off the strut axis, so its point on the
 * upright's strut axis is used (the upright turns about that line, not about a point on the body). */
static void steering_axis(const KcVehicleModel *vm, const double Rv[9], int c, const double a[3], double out[5])
{
    const KcCorner *cn = &vm->corner[c];
    const KcElement *tm = &vm->sys.el[cn->top_mount];
    const KcBody *up = &vm->sys.body[tm->bi], *body = &vm->sys.body[tm->bj];
    double lower[3], dir[3], mount[3], d[3], top[3], ball[3];
    kc_body_point(up, tm->ri, lower);
    m3_mul_vec(dir, up->R, tm->ai);
    kc_body_point(body, tm->rj, mount);
    v3_sub(d, mount, lower);
    double slide = v3_dot(d, dir); /* strut_lower to the top mount along the strut: the damper length */
    v3_copy(top, lower);
    v3_axpy(top, slide, dir);
    kc_corner_axis_lower_point(&vm->sys, cn, top, ball);
    axis_outputs(vm, Rv, cn, a, top, ball, out);
    out[4] = slide;
}

/* Steering axis of a double wishbone corner: the line through its two ball joints on the upright; the damper
 * is the coilover, its length the spring element's. */
static void ball_joint_axis(const KcVehicleModel *vm, const double Rv[9], int c, const double a[3], double out[5])
{
    const KcCorner *cn = &vm->corner[c];
    const KcBody *up = &vm->sys.body[cn->carrier];
    double top[3], ball[3];
    kc_body_point(up, cn->upper_local, top);
    kc_body_point(up, cn->ball_local, ball);
    axis_outputs(vm, Rv, cn, a, top, ball, out);
    out[4] = vm->sys.el[cn->spring].length;
}

KC_FLATTEN void kc_rig_outputs(const KcRig *rig, KcVehicleModel *vm, KcValues *v)
{
    /* The elements' results are those of the residual at this state (the solve's last evaluation). */
    double *r = v->real;
    double origin[3], Rv[9], ground[3];
    vehicle_axes(rig, vm, origin, Rv);
    if (rig->locked) v3_copy(ground, rig->ground_origin); else floating_origin(vm, ground);
    const KcBody *t = &vm->sys.body[vm->chassis];
    double axle[KC_NCORNER][3]; /* each corner's outward axle (world) */

    for (int c = 0; c < KC_NCORNER; c++) {
        const KcCorner *cn = &vm->corner[c];
        double wc[3], a[3], *aw = axle[c];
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
        double steer = cn->side > 0 ? kc_atan2(-a[0], a[1]) : kc_atan2(a[0], -a[1]);
        r[VR_FL_STEER + c] = steer;
        r[VR_FL_TOE + c] = cn->side > 0 ? -steer : steer;
        r[VR_FL_CAMBER + c] = -kc_asin(a[2]);

        /* Spin: rotation of the carrier since set-up about the axle pointing left (+ = rolling forward). */
        double cur[9], dR[9], psi[3], left[3];
        carrier_in_v(vm, Rv, c, cur);
        m3_mul_t(dR, cur, rig->carrier_ref[c]);
        m3_log(psi, dR);
        v3_scale(left, a, (double)cn->side);
        r[VR_FL_SPIN + c] = v3_dot(psi, left);
        r[VR_FL_ROT_X + c] = psi[0];
        r[VR_FL_ROT_Y + c] = psi[1];
        r[VR_FL_ROT_Z + c] = psi[2];

        /* Pad on tyre, ground axes (level, so rig-frame components carry over). */
        const KcElement *ty = &vm->sys.el[cn->tyre];
        r[VR_FL_FX + c] = ty->wrench_cp[0];
        r[VR_FL_FY + c] = ty->wrench_cp[1];
        r[VR_FL_FZ + c] = ty->wrench_cp[2];
        r[VR_FL_MX + c] = ty->wrench_cp[3];
        r[VR_FL_MY + c] = ty->wrench_cp[4];
        r[VR_FL_MZ + c] = ty->wrench_cp[5];
        {
            double pad[3];
            for (int k = 0; k < 2; k++)
                pad[k] = ty->pad_mode[k] ? ty->pad_pos[k]
                       : ty->point[k] + (ty->rate[k] > 0.0 ? ty->wrench_cp[k] / ty->rate[k] : 0.0);
            pad[2] = ty->pad_mode[2] ? ty->pad_pos[2] : kc_tyre_yaw(aw, ty->side);
            r[VR_FL_PAD_X_POS + c] = pad[0] - rig->pad_ref[c][0];
            r[VR_FL_PAD_Y_POS + c] = pad[1] - rig->pad_ref[c][1];
            r[VR_FL_PAD_YAW_POS + c] = pad[2] - rig->pad_ref[c][2];
            const KcControl *ctrl = &vm->sys.ctrl;
            r[VR_FL_CTRL_REF + c] = ctrl->quantity[c] == KC_CTRL_TRAVEL ? ctrl->ref_travel[c] : ctrl->ref_load[c];
        }
        r[VR_FL_FZ_SETUP + c] = rig->fz_ref[c];
        r[VR_FL_CP_X + c] = ty->point[0] - ground[0];
        r[VR_FL_CP_Y + c] = ty->point[1] - ground[1];

        const KcElement *sp = &vm->sys.el[cn->spring];
        r[VR_FL_SPRING_LENGTH + c] = sp->length;
        r[VR_FL_SPRING_FORCE + c] = -sp->force;
    }
    {
        /* Body bushings: x, y, z (vehicle axes), torsion, conical of each one the corner reports. */
        static const int vr[4][2] = {
            {VR_FL_LCA_FRONT_BUSHING_DX, VR_FL_LCA_REAR_BUSHING_DX}, {VR_FR_LCA_FRONT_BUSHING_DX, VR_FR_LCA_REAR_BUSHING_DX},
            {VR_RL_PIVOT_BUSHING_DX, -1}, {VR_RR_PIVOT_BUSHING_DX, -1},
        };
        for (int c = 0; c < KC_NCORNER; c++)
            for (int k = 0; k < 2; k++) {
                if (vr[c][k] < 0) continue;
                double dw[3] = {0.0, 0.0, 0.0}, dv[3] = {0.0, 0.0, 0.0}, tor = 0.0, con = 0.0;
                int b = vm->corner[c].bushing[k];
                if (b >= 0) {
                    const KcElement *e = &vm->sys.el[b];
                    kc_bushing_deflection(e, &vm->sys.body[e->bi], dw, &tor, &con);
                    m3_tmul_vec(dv, Rv, dw);
                }
                for (int q = 0; q < 3; q++) r[vr[c][k] + q] = dv[q];
                r[vr[c][k] + 3] = tor;
                r[vr[c][k] + 4] = con;
            }
    }
    {
        static const int vr[2][5] = {
            {VR_FL_CASTER, VR_FL_KPI, VR_FL_SCRUB_RADIUS, VR_FL_TRAIL, VR_FL_DAMPER_LENGTH},
            {VR_FR_CASTER, VR_FR_KPI, VR_FR_SCRUB_RADIUS, VR_FR_TRAIL, VR_FR_DAMPER_LENGTH},
        };
        for (int c = 0; c < 2; c++) {
            double g[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
            if (vm->corner[c].top_mount >= 0) steering_axis(vm, Rv, c, axle[c], g);
            else if (vm->corner[c].axis_upper) ball_joint_axis(vm, Rv, c, axle[c], g);
            for (int k = 0; k < 5; k++) r[vr[c][k]] = g[k];
        }
    }
    {
        const KcSteering *st = &vm->steering;
        KcElement *drive = &vm->sys.el[st->drive];
        double torque, assist, angle;
        double slide = kc_rack_drive_slide(drive, &vm->sys.body[drive->bi], &vm->sys.body[drive->bj]);
        kc_rack_drive_results(drive, slide, &torque, &assist, &angle);
        double rack_force = 0.0, ey[3];
        m3_mul_vec(ey, t->R, drive->ai);
        for (int k = 0; k < 2; k++) /* the tie rods act on the rack through slot i; their loads are the residual's */
            rack_force += v3_dot(vm->sys.el[st->tie_rod[k]].f_i, ey);
        r[VR_STEERING_HANDWHEEL_ANGLE] = angle;
        r[VR_STEERING_RACK_TRAVEL] = slide;
        r[VR_STEERING_HANDWHEEL_TORQUE] = torque;
        r[VR_STEERING_RACK_FORCE] = rack_force;
        r[VR_STEERING_ASSIST_FORCE] = assist;
    }
    r[VR_BODY_Z] = t->q[0];
    r[VR_BODY_ROLL] = t->q[1];
    r[VR_BODY_PITCH] = t->q[2];
    r[VR_TABLE_POSE_Z] = t->q[0] - rig->q_ref[0];
    r[VR_TABLE_POSE_ROLL] = t->q[1] - rig->q_ref[1];
    r[VR_TABLE_POSE_PITCH] = t->q[2] - rig->q_ref[2];
    {
        double e[3] = {0.0, 0.0, 0.0};
        int used = 0;
        for (int c = 0; c < KC_NCORNER; c++)
            for (int k = 0; k < 3; k++) used |= vm->sys.ctrl.M[c][k] != 0.0;
        if (used) kc_control_dof_errors(&vm->sys.ctrl, &vm->sys, e); /* all zero without a matrix */
        r[VR_CTRL_ERROR_Z] = e[0];
        r[VR_CTRL_ERROR_ROLL] = e[1];
        r[VR_CTRL_ERROR_PITCH] = e[2];
    }
    r[VR_SETUP_ORIGIN_X] = ground[0];
    r[VR_SETUP_ORIGIN_Y] = ground[1];
    v->boolean[VR_SETUP_LOCKED] = rig->locked;
}

void kc_rig_axes(const KcRig *rig, const KcVehicleModel *vm, double origin[3], double Rv[9], double ground[3])
{
    vehicle_axes(rig, vm, origin, Rv);
    if (rig->locked) v3_copy(ground, rig->ground_origin); else floating_origin(vm, ground);
}
