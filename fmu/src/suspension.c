/* suspension.c -- helpers shared by the suspension templates. */
#include "suspension.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "linalg.h"
#include "tyre.h"

void kc_mirror(double out[3], const double left[3], int side)
{
    out[0] = left[0];
    out[1] = side * left[1];
    out[2] = left[2];
}

void kc_local(const KcBuildContext *c, int b, const double x[3], double out[3])
{
    const KcBody *body = &c->sys->body[b];
    double d[3];
    v3_sub(d, x, body->p);
    m3_tmul_vec(out, body->R, d);
}

static int add(KcBuildContext *c, KcElement *e)
{
    int idx = kc_sys_add_element(c->sys, e);
    if (idx < 0)
        snprintf(c->err, c->errlen, "element '%s': no room for it (out of memory after %d elements)", e->name,
                 c->sys->nel);
    return idx;
}

static void init_element(KcElement *e, const char *name, int kind, int bi, int bj)
{
    memset(e, 0, sizeof(*e));
    snprintf(e->name, sizeof e->name, "%s", name);
    e->kind = kind;
    e->bi = bi;
    e->bj = bj;
}

/* An element between a line of body i (through x_line along dir) and a point of body j; u: unit dir. */
static void init_line_element(KcBuildContext *c, KcElement *e, const char *name, int kind, int bi, int bj,
                              const double x_line[3], const double dir[3], const double x_point[3], double u[3])
{
    init_element(e, name, kind, bi, bj);
    kc_local(c, bi, x_line, e->ri);
    v3_normalize(u, dir);
    m3_tmul_vec(e->ai, c->sys->body[bi].R, u);
    kc_local(c, bj, x_point, e->rj);
}

int kc_add_ball(KcBuildContext *c, const char *name, int bi, int bj, const double x[3])
{
    KcElement e;
    init_element(&e, name, KC_EL_BALL, bi, bj);
    kc_local(c, bi, x, e.ri);
    kc_local(c, bj, x, e.rj);
    return add(c, &e);
}

/* Two unit vectors completing the unit vector a to an orthonormal basis. */
static void normals(const double a[3], double n1[3], double n2[3])
{
    double t[3] = {1.0, 0.0, 0.0};
    if (a[0] * a[0] > 0.5) v3_set(t, 0.0, 1.0, 0.0);
    v3_cross(n1, a, t);
    v3_normalize(n1, n1);
    v3_cross(n2, a, n1);
}

int kc_add_revolute(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3])
{
    KcElement e;
    double a[3], n1[3], n2[3];
    init_element(&e, name, KC_EL_REVOLUTE, bi, bj);
    kc_local(c, bi, x, e.ri);
    kc_local(c, bj, x, e.rj);
    v3_normalize(a, axis);
    normals(a, n1, n2);
    m3_tmul_vec(e.ai, c->sys->body[bi].R, a);
    m3_tmul_vec(e.e1, c->sys->body[bj].R, n1);
    m3_tmul_vec(e.e2, c->sys->body[bj].R, n2);
    return add(c, &e);
}

int kc_add_distance(KcBuildContext *c, const char *name, int bi, int bj, const double xi[3], const double xj[3])
{
    KcElement e;
    init_element(&e, name, KC_EL_DISTANCE, bi, bj);
    kc_local(c, bi, xi, e.ri);
    kc_local(c, bj, xj, e.rj);
    e.L0 = v3_dist(xi, xj);
    return add(c, &e);
}

int kc_add_inline(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                  const double dir[3], const double x_point[3])
{
    KcElement e;
    double u[3], n1[3], n2[3];
    init_line_element(c, &e, name, KC_EL_INLINE, bi, bj, x_line, dir, x_point, u);
    normals(u, n1, n2);
    m3_tmul_vec(e.e1, c->sys->body[bi].R, n1);
    m3_tmul_vec(e.e2, c->sys->body[bi].R, n2);
    return add(c, &e);
}

int kc_add_spring(KcBuildContext *c, const char *name, int bi, int bj, const double xi[3], const double xj[3],
                  double k, double L0, const KcStop *bump, const KcStop *rebound)
{
    KcElement e;
    init_element(&e, name, KC_EL_SPRING, bi, bj);
    kc_local(c, bi, xi, e.ri);
    kc_local(c, bj, xj, e.rj);
    e.k = k;
    e.L0 = L0;
    if (bump) e.bump = *bump;
    if (rebound) e.rebound = *rebound;
    return add(c, &e);
}

int kc_add_torsion(KcBuildContext *c, const char *name, int bi, int bj, const double axis[3], double k)
{
    /* A bushing with only a torsional rate: its twist is the axial part of the relative rotation
     * (log map), exact gradient and all, so bar and beam stay conservative and mirror-symmetric
     * when their ends also tilt in compliant bushings. */
    double x[3];
    v3_copy(x, c->sys->body[bi].p);
    KcBushingSpec torsion = {{0.0, 0.0, k, 0.0}, {NULL, NULL, NULL, NULL}, 0.0, {0.0, 0.0}, {0.0, 0.0}, name};
    return kc_add_bushing(c, name, bi, bj, x, axis, &torsion);
}

int kc_add_tyre(KcBuildContext *c, const char *name, int carrier, int side, const double wc[3],
                const double axle[3], double radius, const double rates[6])
{
    KcElement e;
    init_element(&e, name, KC_EL_TYRE, carrier, -1);
    kc_local(c, carrier, wc, e.ri);
    m3_tmul_vec(e.ai, c->sys->body[carrier].R, axle);
    e.L0 = radius;
    for (int k = 0; k < 6; k++) e.rate[k] = rates[k];
    e.side = side;
    e.w = 0.0;     /* pad surface at ground height */
    e.eps = 1e-4;  /* lift-off regularisation (m): force error below 1e-5 of the static load */
    e.lean_ref = kc_tyre_lean(axle, side);
    for (int k = 0; k < 2; k++) e.pad_pos[k] = wc[k];
    e.pad_pos[2] = kc_tyre_yaw(axle, side);
    int idx = add(c, &e);
    if (idx < 0) return -1;
    char hub[KC_NAME_LEN];
    snprintf(hub, sizeof hub, "hub_clamp%s", name + (strlen(name) > 3 ? strlen(name) - 3 : 0));
    init_element(&e, hub, KC_EL_HUBLOAD, carrier, -1);
    kc_local(c, carrier, wc, e.ri);
    if (add(c, &e) < 0) return -1;
    return idx;
}

int kc_add_weight(KcBuildContext *c, const char *name, int b, const double x[3], double mass)
{
    KcElement e;
    init_element(&e, name, KC_EL_POINTLOAD, b, -1);
    kc_local(c, b, x, e.ri);
    v3_set(e.ai, 0.0, 0.0, -mass * c->gravity);
    return add(c, &e);
}

int kc_add_body(KcBuildContext *c, const char *name, const double ref[3])
{
    int b = kc_sys_add_body(c->sys, name, KC_BODY_FREE, ref);
    if (b < 0)
        snprintf(c->err, c->errlen, "body '%s': no room for it (out of memory after %d bodies)", name, c->sys->nbody);
    return b;
}

void kc_axle_from_toe_camber(double out[3], double toe, double camber, int side)
{
    out[0] = sin(toe) * cos(camber);
    out[1] = side * cos(toe) * cos(camber);
    out[2] = -sin(camber);
}

int kc_check_distinct(KcBuildContext *c, const double a[3], const char *key_a, const double b[3],
                      const char *key_b, double min_dist, const char *what)
{
    double d = v3_dist(a, b);
    if (d >= min_dist) return 0;
    snprintf(c->err, c->errlen, "keys '%s' and '%s': %s has length %.3f mm (expected at least %.1f mm)",
             key_a, key_b, what, d * 1e3, min_dist * 1e3);
    return -1;
}

int kc_check_stop_lengths(KcBuildContext *c, const char *axle, double bump, double rebound)
{
    if (bump < rebound) return 0;
    snprintf(c->err, c->errlen, "keys '%s.bump_stop.length_mm' (%.1f) and '%s.rebound_stop.length_mm' (%.1f): "
             "expected the bump stop length below the rebound stop length", axle, bump * 1e3, axle, rebound * 1e3);
    return -1;
}

int kc_check_anti_roll_bar(KcBuildContext *c, double rate, const double pivot[3], const double arm_end[3],
                           const double link_end[3], const char *key_pivot, const char *key_arm, const char *key_link)
{
    if (kc_check_distinct(c, arm_end, key_arm, link_end, key_link, 0.001, "the drop link")) return -1;
    /* The bar arm end must lie off the bar axis (parallel to y). */
    double arm = hypot(arm_end[0] - pivot[0], arm_end[2] - pivot[2]);
    if (rate > 0.0 && arm < 0.01) {
        snprintf(c->err, c->errlen, "key '%s': the anti-roll bar arm is %.1f mm long about the bar axis "
                 "(expected at least 10 mm)", key_arm, arm * 1e3);
        return -1;
    }
    /* The drop link must be able to turn the bar: its line must pass the bar axis at a distance. */
    double link[3], r[3], ey[3] = {0.0, 1.0, 0.0}, t[3];
    v3_sub(link, link_end, arm_end);
    v3_normalize(link, link);
    v3_sub(r, arm_end, pivot);
    v3_cross(t, ey, r);
    if (fabs(v3_dot(link, t)) < 0.005) {
        snprintf(c->err, c->errlen, "keys '%s', '%s' and '%s': the drop link passes %.1f mm from the anti-roll bar "
                 "axis (expected at least 5 mm): the bar cannot be assembled", key_pivot, key_arm, key_link,
                 fabs(v3_dot(link, t)) * 1e3);
        return -1;
    }
    return 0;
}

int kc_check_left(KcBuildContext *c, const double p[3], const char *key)
{
    if (p[1] > 0.0) return 0;
    snprintf(c->err, c->errlen,
             "key '%s': expected a left-side point (y > 0 mm; the right side is mirrored), got y = %.3f mm",
             key, p[1] * 1e3);
    return -1;
}

/* The system's tables hold what the vehicle-file reader stores (a mirrored half table included). */
typedef char kc_curve_holds_a_vehicle_table[(KC_CURVE_CAP >= 2 * KC_VEHICLE_CURVE_POINTS - 1) ? 1 : -1];

static int has_curve(const KcVehicleCurve *curve)
{
    return curve != NULL && curve->n > 0;
}

int kc_is_compliant(const KcBuildContext *c, const KcBushingSpec *b)
{
    if (c->kinematic) return 0;
    /* Friction acts on the bushing's deflection: on an ideal joint (no rate, no table) it would vanish. */
    if (b->friction[0] > 0.0 || b->friction[1] > 0.0) return 1;
    for (int k = 0; k < 4; k++)
        if (b->rate[k] > 0.0 || has_curve(b->curve[k])) return 1;
    return 0;
}

int kc_is_compliant_rate(const KcBuildContext *c, double rate)
{
    return !c->kinematic && rate > 0.0;
}

/* 1 + index of a vehicle table in the system's curves, copied there on first use; -1 when full. */
static int curve_ref(KcBuildContext *c, const KcVehicleCurve *curve)
{
    KcSystem *s = c->sys;
    for (int k = 0; k < s->ncurve; k++)
        if (c->curve_src[k] == curve) return k + 1;
    if (curve->n < 2 || curve->n > KC_CURVE_CAP) {
        snprintf(c->err, c->errlen, "a force-deflection table of %d points: expected 2..%d", curve->n, KC_CURVE_CAP);
        return -1;
    }
    void *src = (void *)c->curve_src; /* the sources grow with the system's tables, from the same allocator */
    int grown = kc_sys_grow(s, &src, &c->curve_src_room, s->ncurve + 1, sizeof *c->curve_src) == 0;
    if (grown) c->curve_src = (const KcVehicleCurve **)src;
    if (!grown || kc_sys_add_curve(s, curve->x, curve->f, curve->n) < 0) {
        snprintf(c->err, c->errlen, "force-deflection tables: no room (out of memory after %d tables)", s->ncurve);
        return -1;
    }
    c->curve_src[s->ncurve - 1] = curve;
    return s->ncurve;
}

void kc_build_context_release(KcBuildContext *c)
{
    if (c->curve_src && c->sys->grow) c->sys->grow->release((void *)c->curve_src);
    c->curve_src = NULL;
    c->curve_src_room = 0;
}

int kc_add_bushing(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3],
                   const KcBushingSpec *b)
{
    static const int axis_of[6] = {0, 1, 1, 2, 3, 3}; /* axial, radial twice, torsional, conical twice */
    KcElement e;
    double a[3], n1[3], n2[3], F[9];
    init_element(&e, name, KC_EL_BUSHING, bi, bj);
    kc_local(c, bi, x, e.ri);
    kc_local(c, bj, x, e.rj);
    v3_normalize(a, axis);
    normals(a, n1, n2);
    for (int r = 0; r < 3; r++) { F[3 * r] = a[r]; F[3 * r + 1] = n1[r]; F[3 * r + 2] = n2[r]; }
    double ti[9], tj[9];
    m3_transpose(ti, c->sys->body[bi].R);
    m3_transpose(tj, c->sys->body[bj].R);
    m3_mul(e.frame_i, ti, F);
    m3_mul(e.frame_j, tj, F);
    for (int k = 0; k < 6; k++) {
        const KcVehicleCurve *curve = b->curve[axis_of[k]];
        e.rate[k] = b->rate[axis_of[k]];
        if (has_curve(curve) && (e.curve[k] = curve_ref(c, curve)) < 0) return -1;
    }
    e.tau = b->damping_time;
    int elastic = 0;
    for (int k = 0; k < 4; k++) elastic |= b->rate[k] > 0.0 || has_curve(b->curve[k]);
    if (!elastic && (b->friction[0] > 0.0 || b->friction[1] > 0.0)) {
        snprintf(c->err, c->errlen, "key '%s.%s': friction needs a compliant bushing, but all its rates are 0 "
                 "(an ideal joint): give its rates", b->key, b->friction[0] > 0.0 ? "friction_N" : "rotational_friction_Nm");
        return -1;
    }
    static const char *const what[2] = {"friction_N", "rotational_friction_Nm"};
    static const char *const rate_key[2] = {"friction_rate_N_per_mm", "rotational_friction_rate_Nm_per_deg"};
    for (int k = 0; k < 2; k++) {
        if (b->friction[k] > 0.0 && !(b->friction_rate[k] > 0.0)) {
            snprintf(c->err, c->errlen, "key '%s.%s': expected a stick rate > 0 with '%s.%s' given", b->key,
                     rate_key[k], b->key, what[k]);
            return -1;
        }
        e.fric[k] = b->friction[k];
        e.fric_rate[k] = b->friction_rate[k];
    }
    return add(c, &e);
}

int kc_add_inline_spring(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                         const double dir[3], const double x_point[3], double rate)
{
    KcElement e;
    double u[3];
    init_line_element(c, &e, name, KC_EL_INLINE_SPRING, bi, bj, x_line, dir, x_point, u);
    e.k = rate;
    return add(c, &e);
}

int kc_add_tilt_spring(KcBuildContext *c, const char *name, int bi, int bj, const double dir[3], double rate)
{
    KcElement e;
    double u[3];
    init_element(&e, name, KC_EL_TILT_SPRING, bi, bj);
    v3_normalize(u, dir);
    m3_tmul_vec(e.ai, c->sys->body[bi].R, u);
    m3_tmul_vec(e.e1, c->sys->body[bj].R, u);
    e.k = rate;
    return add(c, &e);
}

int kc_add_friction(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                    const double dir[3], const double x_point[3], double coulomb, double stick_rate)
{
    KcElement e;
    double u[3], d[3];
    init_line_element(c, &e, name, KC_EL_FRICTION, bi, bj, x_line, dir, x_point, u);
    e.k = coulomb;
    e.w = stick_rate;
    v3_sub(d, x_point, x_line);
    e.slide_n = v3_dot(d, u);
    return add(c, &e);
}

int kc_add_prismatic(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3])
{
    int idx = kc_add_inline(c, name, bi, bj, x, axis, x);
    if (idx < 0) return -1;
    KcElement *e = &c->sys->el[idx];
    e->kind = KC_EL_PRISMATIC;
    e->rows = kc_element_rows(KC_EL_PRISMATIC);
    double a[3], n1[3], n2[3], F[9], tj[9];
    v3_normalize(a, axis);
    normals(a, n1, n2);
    for (int r = 0; r < 3; r++) { F[3 * r] = a[r]; F[3 * r + 1] = n1[r]; F[3 * r + 2] = n2[r]; }
    m3_transpose(tj, c->sys->body[bj].R);
    m3_mul(e->frame_j, tj, F);
    return idx;
}

int kc_add_rack_drive(KcBuildContext *c, const char *name, int chassis, int rack, const double x[3],
                      const double axis[3], const KcRackDriveSpec *d)
{
    KcElement e;
    double u[3];
    init_element(&e, name, KC_EL_RACK_DRIVE, chassis, rack);
    kc_local(c, chassis, x, e.ri);
    kc_local(c, rack, x, e.rj);
    v3_normalize(u, axis);
    m3_tmul_vec(e.ai, c->sys->body[chassis].R, u);
    e.k = c->kinematic ? 0.0 : d->column_rate;
    e.L0 = d->travel_per_rad;
    e.w = d->assist_force;
    e.eps = d->assist_torque;
    e.force_max = d->assist_max;
    e.bump = d->stop;
    e.input[2] = 1.0;
    return add(c, &e);
}

int kc_add_wheel(KcBuildContext *c, const char *sfx, int carrier, const double wc[3], int side, double toe,
                 double camber, double radius, const double rates[6], KcCorner *corner)
{
    char nm[KC_NAME_LEN];
    kc_axle_from_toe_camber(corner->axle_local, toe, camber, side);
    snprintf(nm, sizeof nm, "tyre%s", sfx);
    corner->tyre = kc_add_tyre(c, nm, carrier, side, wc, corner->axle_local, radius, rates);
    corner->hub = corner->tyre + 1;
    return corner->tyre < 0 ? -1 : 0;
}
