/* suspension.h -- what every suspension template builds, and the helpers they share.
 *
 * A template turns named left-side hardpoints (design frame, SI) into bodies and elements,
 * mirrored for the right side, and records per corner which bodies and elements the rig
 * reads its outputs from. */
#ifndef KC_SUSPENSION_H
#define KC_SUSPENSION_H

#include <stddef.h>

#include "kc_vehicle_schema.h"
#include "system.h"

typedef struct KcCorner {
    int side;            /* +1 left, -1 right */
    int carrier;         /* body carrying the wheel (upright or trailing arm) */
    int spring, tyre, hub; /* element indices (the spring element carries the bump and rebound stops) */
    double axle_local[3];/* outward axle in the carrier's axes */
    double wc_design[3]; /* wheel centre, design frame */
    double wc_local[3];  /* wheel centre in the carrier's axes: 0 where the carrier's reference point is the wheel
                          * centre (upright, trailing arm), the spindle's place on the body of a solid axle */
    /* Steering axis (MacPherson): the top mount element (its line is the strut axis of the carrier, its
     * point the mount on the body) and the lower ball joint in the carrier's axes; top_mount = -1 where
     * the corner has no steering axis (twist beam). */
    int top_mount;
    int bushing[2];      /* body bushings the outputs report (front: LCA front, rear; twist beam: pivot); -1 none */
    double ball_local[3];
    /* A lower arm of separate links (MacPherson two-link): their count (0: an A-arm or none, the lower ball
     * joint is ball_local) and, per link, the element holding its outer end on the carrier (lower_arm.h). */
    int lower_links;
    int lower_link[2];
    /* A steering axis through two ball joints on the carrier (double wishbone, top_mount = -1): 1, and the
     * upper ball joint in the carrier's axes (the lower one is ball_local); the damper is then the spring
     * element's line (a coilover). 0 elsewhere. */
    int axis_upper;
    double upper_local[3];
} KcCorner;

typedef struct KcBuildContext {
    KcSystem *sys;
    int chassis;         /* table body (vehicle body clamped to the table) */
    double gravity;      /* m/s^2 */
    int kinematic;       /* 1: every compliant connection is built as its ideal joint */
    char *err;
    size_t errlen;
    const KcVehicleCurve **curve_src; /* vehicle tables already copied into sys->curve (grown through sys->grow, as
                                       * the system's tables; kc_build_context_release frees it) */
    int curve_src_room;
} KcBuildContext;

/* Frees what the context holds (curve_src) once the assembly is over. */
void kc_build_context_release(KcBuildContext *c);

/* Mirror a left-side design point: y -> side * y. */
void kc_mirror(double out[3], const double left[3], int side);
/* Local coordinates of design point x on body b (bodies start at identity orientation). */
void kc_local(const KcBuildContext *c, int b, const double x[3], double out[3]);
/* Element builders; each returns the element index or -1 (with err set). Names get the corner suffix. */
int kc_add_ball(KcBuildContext *c, const char *name, int bi, int bj, const double x[3]);
/* Revolute joint at x about axis (both design frame). */
int kc_add_revolute(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3]);
/* Point x_point of body j on the line of body i through x_line along dir. */
int kc_add_inline(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                  const double dir[3], const double x_point[3]);
/* Two-force member between xi on body i and xj on body j, its design length kept. */
int kc_add_distance(KcBuildContext *c, const char *name, int bi, int bj, const double xi[3], const double xj[3]);
/* Axial spring of rate k and free length L0 between xi on body i and xj on body j, with its stops
 * (NULL: none). */
int kc_add_spring(KcBuildContext *c, const char *name, int bi, int bj, const double xi[3], const double xj[3],
                  double k, double L0, const KcStop *bump, const KcStop *rebound);
/* Torsion spring between i and j about axis (rate k, N.m/rad). */
int kc_add_torsion(KcBuildContext *c, const char *name, int bi, int bj, const double axis[3], double k);
/* Stand-still tyre; rates: longitudinal, lateral, vertical (N/m), lean, -, yaw (N.m/rad). Also adds
 * the corner's hub-clamp load element; returns the tyre's index (the hub load is the next one). */
int kc_add_tyre(KcBuildContext *c, const char *name, int carrier, int side, const double wc[3],
                const double axle[3], double radius, const double rates[6]);
/* A bushing of the vehicle file: rates axial, radial (N/m), torsional, conical (N.m/rad); the
 * force-deflection table of each (NULL or n = 0: the rate); damping time constant (s). */
typedef struct KcBushingSpec {
    double rate[4];
    const KcVehicleCurve *curve[4];
    double damping_time;
    double friction[2];      /* Dahl friction, translational (N) and rotational (N.m) axes; 0 none */
    double friction_rate[2]; /* its stick rates (N/m, N.m/rad) */
    const char *key;         /* the bushing's vehicle-file key, for messages */
} KcBushingSpec;
/* The spec of bushing `prefix` of the vehicle file (e.g. v->front_bushings_lca_front, "front.bushings.lca_front"). */
#define KC_BUSHING_SPEC(prefix, key)                                                                         \
    ((KcBushingSpec){{prefix##_axial, prefix##_radial, prefix##_torsional, prefix##_conical},              \
                     {&prefix##_axial_curve, &prefix##_radial_curve, &prefix##_torsional_curve,               \
                      &prefix##_conical_curve},                                                              \
                     prefix##_damping_time,                                                                  \
                     {prefix##_friction, prefix##_rotational_friction},                                     \
                     {prefix##_friction_rate, prefix##_rotational_friction_rate},                           \
                     key})
/* 6-DOF bushing at x with its axis along `axis`. */
int kc_add_bushing(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3],
                   const KcBushingSpec *b);
/* A connection that is a bushing unless the vehicle is kinematic or it has neither a rate nor a table. */
int kc_is_compliant(const KcBuildContext *c, const KcBushingSpec *b);
/* A one-rate connection (tie rod, top mount) that is compliant unless kinematic or of rate 0. */
int kc_is_compliant_rate(const KcBuildContext *c, double rate);
int kc_add_inline_spring(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                         const double dir[3], const double x_point[3], double rate);
/* Conical rate (N.m/rad) against the axis dir of body i tilting relative to body j (bushing.h). */
int kc_add_tilt_spring(KcBuildContext *c, const char *name, int bi, int bj, const double dir[3], double rate);
int kc_add_friction(KcBuildContext *c, const char *name, int bi, int bj, const double x_line[3],
                    const double dir[3], const double x_point[3], double coulomb, double stick_rate);
/* Prismatic joint: body j slides along axis through x of body i. */
int kc_add_prismatic(KcBuildContext *c, const char *name, int bi, int bj, const double x[3], const double axis[3]);
/* Steering column, pinion, assist (its boost curve and limit) and the rack's travel stops on the rack's
 * slide (steering.h). */
typedef struct KcRackDriveSpec {
    double column_rate, travel_per_rad, assist_force, assist_torque, assist_max;
    KcStop stop;
} KcRackDriveSpec;
int kc_add_rack_drive(KcBuildContext *c, const char *name, int chassis, int rack, const double x[3],
                      const double axis[3], const KcRackDriveSpec *d);
int kc_add_weight(KcBuildContext *c, const char *name, int b, const double x[3], double mass);
int kc_add_body(KcBuildContext *c, const char *name, const double ref[3]);

/* Outward axle from static toe (+ in) and camber (+ top out): (sin t cos c, side cos t cos c, -sin c). */
void kc_axle_from_toe_camber(double out[3], double toe, double camber, int side);
/* A corner's wheel on `carrier` (centre wc, the corner's side): its axle from `toe` and `camber` (rad) into
 * corner->axle_local, the stand-still tyre of unloaded `radius` and `rates` (kc_add_tyre's) with its hub
 * clamp (corner->tyre, ->hub; tyre element "tyre<sfx>"). Returns 0 or -1. */
int kc_add_wheel(KcBuildContext *c, const char *sfx, int carrier, const double wc[3], int side, double toe,
                 double camber, double radius, const double rates[6], KcCorner *corner);

/* The lower point of the corner's steering axis (world), given its upper point `top` on the strut axis: the
 * lower ball joint of an A-arm, or, for separate lower links, the point where the line from `top` meets
 * both link lines (the instantaneous axis of the carrier: lower_arm.c). */
void kc_corner_axis_lower_point(const KcSystem *s, const KcCorner *cn, const double top[3], double out[3]);

/* Geometry checks that name the vehicle-file keys involved; return -1 and set err on failure. */
int kc_check_distinct(KcBuildContext *c, const double a[3], const char *key_a, const double b[3],
                      const char *key_b, double min_dist, const char *what);
int kc_check_left(KcBuildContext *c, const double p[3], const char *key);
/* An anti-roll bar about the line through `pivot` parallel to y: its drop link (arm_end to link_end) of some
 * length, its arm (pivot to arm_end) at least 10 mm off the axis when the bar has a rate, the drop link's
 * line at least 5 mm from the axis (else it cannot turn the bar). */
int kc_check_anti_roll_bar(KcBuildContext *c, double rate, const double pivot[3], const double arm_end[3],
                           const double link_end[3], const char *key_pivot, const char *key_arm, const char *key_link);
/* The axle's ("front", "rear") bump stop length below its rebound stop length. */
int kc_check_stop_lengths(KcBuildContext *c, const char *axle, double bump, double rebound);

#endif
