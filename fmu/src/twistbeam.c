/* twistbeam.c -- twist-beam rear axle template.
 *
 * Two trailing arms, each on the body through its pivot bushing, joined at the shear centre of the
 * beam's cross-section (on the centre line) by a bushing: the beam's axial and shear rates (far above
 * the pivot bushings'), its twist about y (its torsional rate), and its bending about x and z (two
 * torsion springs). In opposite travel each arm therefore turns about the line through its pivot and
 * the shear centre; in parallel travel both turn as one about the pivot axis.
 *
 * Kinematic (ideal pivots): the pivots are balls and the beam is rigid in bending: its axis (y through
 * the shear centre) stays one straight line in both arms, a cylindrical joint made of two inline joints
 * (a point of each arm on the other's axis, half the pivot track apart). The arms may slide along that
 * axis (the second-order give a real axle takes in its pivot bushings' axial rates); a ball there with
 * ball pivots would make one row redundant (a lateral force at the shear centre against the pivots and
 * a bending couple balance each other). The twist stays a spring. */
#include "twistbeam.h"

#include <stdio.h>

#include "linalg.h"
#include "rear_axle.h"

#define HP(name) v->rear_hardpoints_##name
#define KEY(name) "rear.hardpoints." #name
#define TB(name) v->rear_twist_beam_##name

/* The shear centre (on the centre line) must stand off the pivot axis in the side view: on the axis the
 * arms' joint there would not locate them (rows dependent) and the beam would be two trailing arms. */
#define SHEAR_CENTRE_OFFSET_MIN 0.02

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v)
{
    const double *left[] = {HP(pivot), HP(wheel_center), HP(spring_upper), HP(spring_lower)};
    const char *keys[] = {KEY(pivot), KEY(wheel_center), KEY(spring_upper), KEY(spring_lower)};
    for (size_t i = 0; i < sizeof(left) / sizeof(left[0]); i++)
        if (kc_check_left(c, left[i], keys[i])) return -1;
    if (kc_check_distinct(c, HP(pivot), KEY(pivot), HP(wheel_center), KEY(wheel_center), 0.05,
                          "the trailing arm")) return -1;
    if (kc_check_distinct(c, HP(spring_upper), KEY(spring_upper), HP(spring_lower), KEY(spring_lower), 0.01,
                          "the coil spring")) return -1;
    if (kc_check_stop_lengths(c, "rear", v->rear_bump_stop_length, v->rear_rebound_stop_length)) return -1;
    double dx = TB(shear_centre_x) - HP(pivot)[0], dz = TB(shear_centre_z) - HP(pivot)[2];
    if (dx * dx + dz * dz < SHEAR_CENTRE_OFFSET_MIN * SHEAR_CENTRE_OFFSET_MIN) {
        snprintf(c->err, c->errlen, "keys 'rear.twist_beam.shear_centre_x_mm' (%.1f) and "
                 "'rear.twist_beam.shear_centre_z_mm' (%.1f): expected the shear centre at least %.0f mm from "
                 "the pivot axis (pivot x %.1f, z %.1f) in the side view",
                 TB(shear_centre_x) * 1e3, TB(shear_centre_z) * 1e3, SHEAR_CENTRE_OFFSET_MIN * 1e3,
                 HP(pivot)[0] * 1e3, HP(pivot)[2] * 1e3);
        return -1;
    }
    return 0;
}

/* The beam between the arms (arm[0] left, arm[1] right). Compliant: a bushing at the shear centre with the
 * beam's axial and shear rates and its twist about y, and its two bending springs; kinematic: its twist
 * spring and the cylindrical joint along its axis. */
static int add_beam(KcBuildContext *c, const KcVehicleParams *v, const int arm[2])
{
    double sc[3] = {TB(shear_centre_x), 0.0, TB(shear_centre_z)};
    double xaxis[3] = {1.0, 0.0, 0.0}, yaxis[3] = {0.0, 1.0, 0.0}, zaxis[3] = {0.0, 0.0, 1.0};
    if (!c->kinematic) {
        /* Finite translation rates, not a ball: loads passed through an ideal joint would move no wheel, and
         * the axle's compliance matrix would lose three directions (only semi-definite). The bushing's conical
         * rate takes the lower bending rate about both x and z, a torsion spring the rest about the stiffer
         * axis (the same energy as one spring per axis, in fewer elements). Each is a pair of halves, one in
         * either arm's axes, so the beam stays mirror-symmetric when the arms have turned against each other
         * (one element measures its deflection in its first body's axes). */
        double vert = TB(vertical_bending_rate), horiz = TB(horizontal_bending_rate);
        double conical = vert < horiz ? vert : horiz, rest = vert < horiz ? horiz - vert : vert - horiz;
        const double *rest_axis = vert < horiz ? zaxis : xaxis;
        static const char *const name[2][2] = {{"twist_beam_RL", "beam_bending_RL"},
                                               {"twist_beam_RR", "beam_bending_RR"}};
        for (int k = 0; k < 2; k++) {
            int bi = arm[k], bj = arm[1 - k];
            double rate[4] = {0.5 * TB(axial_rate), 0.5 * TB(shear_rate), 0.5 * TB(torsional_rate), 0.5 * conical};
            KcBushingSpec beam = {{rate[0], rate[1], rate[2], rate[3]}, {NULL, NULL, NULL, NULL}, 0.0, {0.0, 0.0},
                                  {0.0, 0.0}, "rear.twist_beam"};
            if (kc_add_bushing(c, name[k][0], bi, bj, sc, yaxis, &beam) < 0) return -1;
            if (rest > 0.0 && kc_add_torsion(c, name[k][1], bi, bj, rest_axis, 0.5 * rest) < 0) return -1;
        }
        return 0;
    }
    if (kc_add_torsion(c, "twist_beam_R", arm[0], arm[1], yaxis, TB(torsional_rate)) < 0) return -1;
    /* Two points half the pivot track apart on the axis, each of one arm on the other arm's axis: both
     * axes then pass through both points, so they are one line (mirror-symmetric as a pair). */
    double half = 0.5 * HP(pivot)[1];
    double on_left[3] = {sc[0], half, sc[2]}, on_right[3] = {sc[0], -half, sc[2]};
    if (kc_add_inline(c, "beam_axis_RL", arm[1], arm[0], sc, yaxis, on_right) < 0) return -1;
    return kc_add_inline(c, "beam_axis_RR", arm[0], arm[1], sc, yaxis, on_left) < 0 ? -1 : 0;
}

int kc_twistbeam_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2])
{
    if (check_geometry(c, v)) return -1;
    int arm[2];
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        const char *sfx = side > 0 ? "_RL" : "_RR";
        KcCorner *corner = &corners[k];
        char nm[KC_NAME_LEN];
        double pv[3], wc[3], su[3], sl[3];
        kc_mirror(pv, HP(pivot), side);
        kc_mirror(wc, HP(wheel_center), side);
        kc_mirror(su, HP(spring_upper), side);
        kc_mirror(sl, HP(spring_lower), side);
        snprintf(nm, sizeof nm, "trailing_arm%s", sfx);
        arm[k] = kc_add_body(c, nm, wc);
        if (arm[k] < 0) return -1;
        int bad = 0;
        double yaxis[3] = {0.0, 1.0, 0.0};
        snprintf(nm, sizeof nm, "arm_pivot%s", sfx);
        KcBushingSpec spec = KC_BUSHING_SPEC(v->rear_bushings_pivot, "rear.bushings.pivot");
        corner->bushing[0] = corner->bushing[1] = -1;
        if (kc_is_compliant(c, &spec)) {
            corner->bushing[0] = kc_add_bushing(c, nm, c->chassis, arm[k], pv, yaxis, &spec);
            bad |= corner->bushing[0] < 0;
        } else {
            bad |= kc_add_ball(c, nm, c->chassis, arm[k], pv) < 0; /* the beam's join sets the arm's axis */
        }
        snprintf(nm, sizeof nm, "coil_spring%s", sfx);
        corner->spring = kc_add_rear_spring(c, v, nm, c->chassis, arm[k], su, sl);
        bad |= kc_add_rear_wheel(c, v, sfx, arm[k], wc, side, corner);
        snprintf(nm, sizeof nm, "weight_arm%s", sfx);
        bad |= kc_add_weight(c, nm, arm[k], wc, v->rear_unsprung_mass) < 0;
        if (bad || corner->spring < 0 || corner->tyre < 0) return -1;
        corner->side = side;
        corner->carrier = arm[k];
        corner->top_mount = -1; /* a trailing arm has no steering axis */
        v3_copy(corner->wc_design, wc);
    }
    return add_beam(c, v, arm);
}
