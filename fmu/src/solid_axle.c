/* solid_axle.c -- solid-axle rear template: a rigid axle on four links, with a Panhard rod, a Watt's linkage
 * or triangulated.
 *
 * One body, the axle, carries both wheels; the corners read their wheel centres off it (KcCorner.wc_local).
 * Four links hold it to the body: two lower trailing links and two upper links. Each is a rod with a bushing
 * at each end on the compliant car, a distance joint (ball at both ends, no spin of its own) where its
 * bushing has no rate and on the kinematic car. Sideways the axle is held by a Panhard rod (body on one side,
 * axle on the other), by a Watt's linkage or by links angled in plan view (the triangulated four-link).
 *
 * The Watt's linkage is the axle-mounted one (the common layout on rigid rear axles, the crank on the
 * differential housing): a crank turning on the axle about the x axis (an ideal revolute: the bearing),
 * and two rods, from its upper end to the body on one side and from its lower end to the body on the other.
 * Its pivot, and with it the axle, moves to first order on a straight vertical line in bounce, where a
 * Panhard rod's axle end follows the rod's arc.
 *
 * Degrees of freedom of the ideal axle: each link is one distance constraint, so four links leave it two
 * (bounce and roll; the triangulated layout's angled links take the lateral motion out with them). A Panhard
 * rod is a fifth: one degree of freedom is left and the axle cannot roll against the body (the left and right
 * links would have to turn it about different axes). A Watt's linkage is the same count: its crank adds one
 * (its turn on the axle) and its rods take two. On the real car the link bushings give there; with ideal
 * joints the roll binds, so a kinematic car with a Panhard rod or a Watt's linkage is refused (build error
 * naming the keys), not solved with a silently stiff roll. */
#include "solid_axle.h"

#include <math.h>
#include <stdio.h>

#include "linalg.h"
#include "rear_axle.h"

#define HP(name) v->rear_hardpoints_##name
#define SA(name) v->rear_solid_axle_##name
#define KEY(name) "rear.solid_axle." #name

/* Plan-view angle the triangulated layout needs of its angled links (sin of 5 deg): below it the lateral
 * stiffness of the ideal axle is that of a near-singular joint set. */
#define PLAN_ANGLE_MIN 0.087
#define LINK_LENGTH_MIN 0.05
#define PANHARD_LENGTH_MIN 0.2
#define WATT_ROD_LENGTH_MIN 0.2
#define WATT_CRANK_MIN 0.02
#define SIDE_OFFSET_MIN 0.05

/* A bushing of rear.solid_axle.bushings (linear rates only: the schema gives these no tables or friction). */
static KcBushingSpec bushing_spec(double radial, double axial, double torsional, double conical, double damping,
                                  const char *key)
{
    return (KcBushingSpec){{axial, radial, torsional, conical}, {NULL, NULL, NULL, NULL}, damping, {0.0, 0.0},
                           {0.0, 0.0}, key};
}

#define SA_BUSHING(which)                                                                                     \
    bushing_spec(SA(bushings_##which##_radial), SA(bushings_##which##_axial), SA(bushings_##which##_torsional), \
                 SA(bushings_##which##_conical), SA(bushings_##which##_damping_time),                          \
                 "rear.solid_axle.bushings." #which)

/* sin of the angle of the link from body to axle against the vehicle x axis in plan view. */
static double plan_angle(const double body[3], const double axle[3])
{
    double dx = axle[0] - body[0], dy = axle[1] - body[1];
    double n = hypot(dx, dy);
    return n > 0.0 ? fabs(dy) / n : 0.0;
}

static int check_arb(KcBuildContext *c, const KcVehicleParams *v)
{
    if (kc_check_distinct(c, SA(arb_arm_end), KEY(arb_arm_end), SA(droplink_axle), KEY(droplink_axle), 0.001,
                          "the drop link")) return -1;
    double arm = hypot(SA(arb_arm_end)[0] - SA(arb_pivot)[0], SA(arb_arm_end)[2] - SA(arb_pivot)[2]);
    if (arm < 0.01) {
        snprintf(c->err, c->errlen, "key '%s': the anti-roll bar arm is %.1f mm long about the bar axis "
                 "(expected at least 10 mm)", KEY(arb_arm_end), arm * 1e3);
        return -1;
    }
    /* The drop link must turn the bar: its line passes the bar axis (parallel to y) at a distance. */
    double link[3], r[3], ey[3] = {0.0, 1.0, 0.0}, t[3];
    v3_sub(link, SA(droplink_axle), SA(arb_arm_end));
    v3_normalize(link, link);
    v3_sub(r, SA(arb_arm_end), SA(arb_pivot));
    v3_cross(t, ey, r);
    if (fabs(v3_dot(link, t)) < 0.005) {
        snprintf(c->err, c->errlen, "keys '%s', '%s' and '%s': the drop link passes %.1f mm from the anti-roll bar "
                 "axis (expected at least 5 mm): the bar cannot be assembled", KEY(arb_pivot), KEY(arb_arm_end),
                 KEY(droplink_axle), fabs(v3_dot(link, t)) * 1e3);
        return -1;
    }
    return 0;
}

/* Two points as placed on opposite sides of the car, each off the centre line. */
static int check_opposite(KcBuildContext *c, const double a[3], const char *key_a, const double b[3],
                          const char *key_b, const char *what)
{
    if (a[1] * b[1] >= 0.0 || fabs(a[1]) < SIDE_OFFSET_MIN || fabs(b[1]) < SIDE_OFFSET_MIN) {
        snprintf(c->err, c->errlen, "keys '%s' (y = %.1f mm) and '%s' (y = %.1f mm): expected %s on opposite "
                 "sides of the car, each at least %.0f mm off the centre line", key_a, a[1] * 1e3, key_b,
                 b[1] * 1e3, what, SIDE_OFFSET_MIN * 1e3);
        return -1;
    }
    return 0;
}

static int check_panhard(KcBuildContext *c, const KcVehicleParams *v)
{
    const double *pb = SA(panhard_body), *pa = SA(panhard_axle);
    if (check_opposite(c, pb, KEY(panhard_body), pa, KEY(panhard_axle), "the Panhard rod's ends")) return -1;
    return kc_check_distinct(c, pb, KEY(panhard_body), pa, KEY(panhard_axle), PANHARD_LENGTH_MIN, "the Panhard rod");
}

/* The crank's ends above and below its pivot, apart in the y-z plane (the plane it turns in), and the rods
 * to opposite sides: otherwise the crank does not turn as the axle moves sideways, and nothing holds it. */
static int check_watt(KcBuildContext *c, const KcVehicleParams *v)
{
    const double *p = SA(watt_pivot), *uc = SA(watt_upper_crank), *lc = SA(watt_lower_crank);
    const double *ub = SA(watt_upper_body), *lb = SA(watt_lower_body);
    if (uc[2] - p[2] < WATT_CRANK_MIN || p[2] - lc[2] < WATT_CRANK_MIN) {
        snprintf(c->err, c->errlen, "keys '%s' (z = %.1f mm), '%s' (z = %.1f mm) and '%s' (z = %.1f mm): expected "
                 "the Watt's crank's upper end at least %.0f mm above its pivot and its lower end as far below",
                 KEY(watt_upper_crank), uc[2] * 1e3, KEY(watt_pivot), p[2] * 1e3, KEY(watt_lower_crank),
                 lc[2] * 1e3, WATT_CRANK_MIN * 1e3);
        return -1;
    }
    if (check_opposite(c, ub, KEY(watt_upper_body), lb, KEY(watt_lower_body), "the Watt's rods' body joints"))
        return -1;
    /* each rod runs from the crank towards its own side */
    if ((ub[1] - uc[1]) * ub[1] <= 0.0 || (lb[1] - lc[1]) * lb[1] <= 0.0) {
        snprintf(c->err, c->errlen, "keys '%s', '%s', '%s' and '%s': expected each Watt's rod to run outward from "
                 "the crank to its body joint (the upper one to its side, the lower one to the other)",
                 KEY(watt_upper_crank), KEY(watt_upper_body), KEY(watt_lower_crank), KEY(watt_lower_body));
        return -1;
    }
    return kc_check_distinct(c, ub, KEY(watt_upper_body), uc, KEY(watt_upper_crank), WATT_ROD_LENGTH_MIN,
                             "the Watt's upper rod")
           || kc_check_distinct(c, lb, KEY(watt_lower_body), lc, KEY(watt_lower_crank), WATT_ROD_LENGTH_MIN,
                                "the Watt's lower rod") ? -1 : 0;
}

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v)
{
    const double *left[] = {HP(wheel_center), HP(spring_upper), HP(spring_lower), SA(lower_link_body),
                            SA(lower_link_axle), SA(upper_link_body), SA(upper_link_axle), SA(arb_pivot),
                            SA(arb_arm_end), SA(droplink_axle)};
    const char *keys[] = {"rear.hardpoints.wheel_center", "rear.hardpoints.spring_upper", "rear.hardpoints.spring_lower",
                          KEY(lower_link_body), KEY(lower_link_axle), KEY(upper_link_body), KEY(upper_link_axle),
                          KEY(arb_pivot), KEY(arb_arm_end), KEY(droplink_axle)};
    for (size_t i = 0; i < sizeof(left) / sizeof(left[0]); i++)
        if (kc_check_left(c, left[i], keys[i])) return -1;
    if (kc_check_distinct(c, SA(lower_link_body), KEY(lower_link_body), SA(lower_link_axle), KEY(lower_link_axle),
                          LINK_LENGTH_MIN, "the lower link")
        || kc_check_distinct(c, SA(upper_link_body), KEY(upper_link_body), SA(upper_link_axle), KEY(upper_link_axle),
                             LINK_LENGTH_MIN, "the upper link")
        || kc_check_distinct(c, HP(spring_upper), "rear.hardpoints.spring_upper", HP(spring_lower),
                             "rear.hardpoints.spring_lower", 0.01, "the coil spring")) return -1;
    if (v->rear_bump_stop_length >= v->rear_rebound_stop_length) {
        snprintf(c->err, c->errlen, "keys 'rear.bump_stop.length_mm' (%.1f) and 'rear.rebound_stop.length_mm' "
                 "(%.1f): expected the bump stop length below the rebound stop length",
                 v->rear_bump_stop_length * 1e3, v->rear_rebound_stop_length * 1e3);
        return -1;
    }
    if (SA(anti_roll_bar_torsional_rate) > 0.0 && check_arb(c, v)) return -1;
    if (SA(lateral) == KC_REAR_SOLID_AXLE_LATERAL_NONE) {
        double lo = plan_angle(SA(lower_link_body), SA(lower_link_axle));
        double up = plan_angle(SA(upper_link_body), SA(upper_link_axle));
        if (lo < PLAN_ANGLE_MIN && up < PLAN_ANGLE_MIN) {
            snprintf(c->err, c->errlen, "keys 'rear.solid_axle.lateral' (None), '%s', '%s', '%s' and '%s': nothing "
                     "locates the axle sideways: the lower links are %.1f deg and the upper links %.1f deg from the x "
                     "axis in plan view (expected one pair at least %.0f deg, a triangulated four-link, or lateral "
                     "Panhard)", KEY(lower_link_body), KEY(lower_link_axle), KEY(upper_link_body), KEY(upper_link_axle),
                     asin(lo) * 180.0 / KC_PI, asin(up) * 180.0 / KC_PI, asin(PLAN_ANGLE_MIN) * 180.0 / KC_PI);
            return -1;
        }
        return 0;
    }
    int watt = SA(lateral) == KC_REAR_SOLID_AXLE_LATERAL_WATT;
    if (c->kinematic) {
        const char *what = watt ? "Watt" : "Panhard";
        snprintf(c->err, c->errlen, "key 'rear.solid_axle.lateral' (%s) on the kinematic car: with ideal joints "
                 "four links and a %s leave the rigid axle one degree of freedom, so it cannot roll (on the "
                 "real car the link bushings give); run the car compliant, or use lateral None with the upper or "
                 "lower links angled in plan view (triangulated)", what, watt ? "Watt's linkage" : "Panhard rod");
        return -1;
    }
    return watt ? check_watt(c, v) : check_panhard(c, v);
}

/* A rod from xb on the body to xa on the axle: a body with a bushing at each end (axis along `axis`), or a
 * distance joint where the bushing is ideal. Names <name>_body_bushing<sfx>, <name>_axle_bushing<sfx>, the
 * rod body <name><sfx>; a distance joint <name><sfx>. */
static int add_link(KcBuildContext *c, const char *name, const char *sfx, int axle, const double xb[3],
                    const double xa[3], const double axis[3], const KcBushingSpec *spec)
{
    char nm[KC_NAME_LEN];
    snprintf(nm, sizeof nm, "%s%s", name, sfx);
    if (!kc_is_compliant(c, spec)) return kc_add_distance(c, nm, c->chassis, axle, xb, xa) < 0 ? -1 : 0;
    double mid[3];
    v3_add(mid, xb, xa);
    v3_scale(mid, mid, 0.5);
    int rod = kc_add_body(c, nm, mid);
    if (rod < 0) return -1;
    snprintf(nm, sizeof nm, "%s_body_bushing%s", name, sfx);
    if (kc_add_bushing(c, nm, c->chassis, rod, xb, axis, spec) < 0) return -1;
    snprintf(nm, sizeof nm, "%s_axle_bushing%s", name, sfx);
    return kc_add_bushing(c, nm, rod, axle, xa, axis, spec) < 0 ? -1 : 0;
}

/* The Watt's linkage: the crank on the axle in its revolute about x, a rod from each crank end to the body. */
static int add_watt(KcBuildContext *c, const KcVehicleParams *v, int axle)
{
    double xaxis[3] = {1.0, 0.0, 0.0};
    int crank = kc_add_body(c, "watt_crank_R", SA(watt_pivot));
    if (crank < 0 || kc_add_revolute(c, "watt_pivot_R", axle, crank, SA(watt_pivot), xaxis) < 0) return -1;
    KcBushingSpec rod = SA_BUSHING(watt_rod);
    return add_link(c, "watt_upper_rod", "_R", crank, SA(watt_upper_body), SA(watt_upper_crank), xaxis, &rod)
           || add_link(c, "watt_lower_rod", "_R", crank, SA(watt_lower_body), SA(watt_lower_crank), xaxis, &rod)
               ? -1 : 0;
}

int kc_solid_axle_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2])
{
    if (check_geometry(c, v)) return -1;
    double centre[3] = {HP(wheel_center)[0], 0.0, HP(wheel_center)[2]};
    int axle = kc_add_body(c, "solid_axle", centre);
    if (axle < 0 || kc_add_weight(c, "weight_solid_axle", axle, centre, SA(axle_mass)) < 0) return -1;
    double yaxis[3] = {0.0, 1.0, 0.0}, xaxis[3] = {1.0, 0.0, 0.0};
    KcBushingSpec lower = SA_BUSHING(lower_link), upper = SA_BUSHING(upper_link);
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        const char *sfx = side > 0 ? "_RL" : "_RR";
        KcCorner *corner = &corners[k];
        char nm[KC_NAME_LEN];
        double wc[3], su[3], sl[3], lb[3], la[3], ub[3], ua[3];
        kc_mirror(wc, HP(wheel_center), side);
        kc_mirror(su, HP(spring_upper), side);
        kc_mirror(sl, HP(spring_lower), side);
        kc_mirror(lb, SA(lower_link_body), side);
        kc_mirror(la, SA(lower_link_axle), side);
        kc_mirror(ub, SA(upper_link_body), side);
        kc_mirror(ua, SA(upper_link_axle), side);
        if (add_link(c, "lower_link", sfx, axle, lb, la, yaxis, &lower)
            || add_link(c, "upper_link", sfx, axle, ub, ua, yaxis, &upper)) return -1;
        snprintf(nm, sizeof nm, "coil_spring%s", sfx);
        corner->spring = kc_add_rear_spring(c, v, nm, c->chassis, axle, su, sl);
        if (corner->spring < 0 || kc_add_rear_wheel(c, v, sfx, axle, wc, side, corner)) return -1;
        snprintf(nm, sizeof nm, "weight_wheel%s", sfx);
        if (kc_add_weight(c, nm, axle, wc, v->rear_unsprung_mass) < 0) return -1;
        corner->side = side;
        corner->carrier = axle;
        kc_local(c, axle, wc, corner->wc_local);
        v3_copy(corner->wc_design, wc);
        corner->top_mount = -1; /* not steered */
        corner->bushing[0] = corner->bushing[1] = -1; /* link bushing deflections: no channels (yet) */
    }
    if (SA(lateral) == KC_REAR_SOLID_AXLE_LATERAL_PANHARD) {
        KcBushingSpec panhard = SA_BUSHING(panhard);
        if (add_link(c, "panhard_rod", "_R", axle, SA(panhard_body), SA(panhard_axle), xaxis, &panhard)) return -1;
    } else if (SA(lateral) == KC_REAR_SOLID_AXLE_LATERAL_WATT && add_watt(c, v, axle)) {
        return -1;
    }
    if (SA(anti_roll_bar_torsional_rate) <= 0.0) return 0;
    KcBushingSpec arb = SA_BUSHING(arb);
    int to[2] = {axle, axle};
    return kc_add_rear_anti_roll_bar(c, SA(arb_pivot), SA(arb_arm_end), SA(droplink_axle), to, &arb,
                                     SA(anti_roll_bar_torsional_rate));
}
