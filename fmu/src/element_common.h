/* element_common.h -- the layer beneath the element kinds: what an element is (its data), and the helpers the
 * kinds share (wrench accumulation, a point's slide along a line, the stop force).
 *
 * Every connection of the model is an element that computes, from the poses of its
 * bodies, the wrench it applies to each of them. Ideal joints are elements too: they add
 * constraint equations g = 0 and Lagrange multipliers (their reaction loads), and their
 * wrench is G^T lambda. A joint becomes a compliant bushing (issue 3) by changing its kind,
 * not the assembly.
 *
 * The layers: element_common (this) beneath; the kinds (joint.c, spring.c, bushing.c, steering.c, tyre.c) each
 * on it alone; the dispatcher (element.h: kc_element_eval, by kind) above them. A kind never includes the
 * dispatcher or another kind (tests/test_fmu_element_layers.py checks). */
#ifndef KC_ELEMENT_COMMON_H
#define KC_ELEMENT_COMMON_H

#include "body.h"

typedef enum {
    KC_EL_BALL = 1,   /* joint, 3 rows: point rj of j coincides with point ri (+ off) of i */
    KC_EL_INLINE,     /* joint, 2 rows: point rj of j lies on the line of i through ri along ai */
    KC_EL_REVOLUTE,   /* joint, 5 rows: ball at ri/rj, and j turns relative to i only about ai */
    KC_EL_DISTANCE,   /* joint, 1 row: |x_j - x_i| = L0 (two-force member: tie rod, drop link) */
    KC_EL_SPRING,     /* axial spring between two points, with bump and rebound stops on its line (see KcStop) */
    KC_EL_TYRE,       /* stand-still tyre: wheel on body i (centre ri, outward axle ai) on its pad (see tyre.h) */
    KC_EL_POINTLOAD,  /* constant world force (ai, N) at point ri of body i: gravity */
    KC_EL_HUBLOAD,    /* world force (ai, N) and moment (off, N.m) at point ri of body i: the hub clamp */
    KC_EL_BUSHING,    /* 6-DOF bushing, axes frame_i in body i; rates rate[0..2] (N/m), rate[3..5] (N.m/rad) or tables */
    KC_EL_INLINE_SPRING, /* point rj of j held near the line of i (through ri along ai) by rate k: a compliant top mount */
    KC_EL_FRICTION,   /* Dahl friction along the line of i (through ri, along ai) at point rj of j: strut slide */
    KC_EL_PRISMATIC,  /* joint, 5 rows: j slides along i's axis ai through ri (rack in its housing) */
    KC_EL_RACK_DRIVE, /* steering column, pinion and assist acting on the rack's slide (see steering.h) */
    KC_EL_TILT_SPRING /* rate k against the axis ai of body i tilting from its design direction e1 in body j */
} KcElementKind;

/* A stop on a spring's line: touching at `length` (a bump stop below it, a rebound stop above it),
 * rate `rate` reached over `onset` (quadratic onset, kc_stop_force); rate 0: no stop. The stops share
 * the spring's element: one length serves spring and stops (the three act along the same line). */
typedef struct KcStop {
    double length, rate, onset;
} KcStop;

typedef struct KcElement {
    /* What every evaluation reads first, together (one cache line; the name, for messages only, is last). */
    int kind;
    int bi, bj;     /* body indices; bj = -1 for single-body elements */
    int rows;       /* joints: number of constraint rows (0 for force elements) */
    int row0;       /* joints: index of the first multiplier among the unknowns */
    int inactive;        /* disconnected: no wrench; a joint's multipliers are driven to zero */
    double ri[3];   /* point on body i, body i axes */
    double rj[3];   /* point on body j, body j axes */
    double ai[3];   /* axis in body i axes (line, torsion axis, axle) or force (point load) */
    double ui[3];   /* torsion reference vectors, perpendicular to the axis */
    double uj[3];
    double off[3];  /* ball, distance: offset of i's point in body i axes (rack travel) */
    double e1[3];   /* inline: line normals in body i axes; revolute: normals to the axis in body j axes */
    double e2[3];
    double k, L0, w, eps;
    KcStop bump, rebound; /* spring: its stops */
    double lambda[5]; /* joints: Lagrange multipliers (N; N.m for the revolute's axis rows) */
    /* Stand-still tyre and its pad (tyre.h). */
    int side;            /* +1 left, -1 right: turns the outward axle into the axle pointing left */
    int tyre_mode;       /* 0 all components, 1 vertical only, 2 no aligning moment */
    int pad_mode[3];     /* x, y, yaw: 0 force/torque-controlled, 1 position-controlled */
    double rate[6];      /* x, y, z (N/m), about x (lean), y (unused), z (yaw) (N.m/rad) */
    double pad_pos[3];   /* pad x, y (m, rig frame) and yaw (rad) in position mode */
    double pad_cmd[3];   /* pad Fx, Fy (N) and Mz (N.m) in force mode */
    double lean_ref;     /* wheel lean (rad) at which the tyre carries no lean moment */
    double wrench_cp[6]; /* results: pad on tyre, force and moment about the contact point (rig frame) */
    /* Bushing. */
    double frame_i[9];   /* bushing axes (columns) in body i axes: x = the bushing's axis */
    double frame_j[9];   /* the same axes in body j axes at design (zero deflection there) */
    int curve[6];        /* force-deflection table per axis: 1 + index into the system's curves; 0 = rate[k] */
    int frames;          /* frame_i and frame_j compared (a memo, kept by the first evaluation): 0 not yet, 1 the
                          * same bit for bit, 2 not (an element whose frames change afterwards sets it back to 0) */
    double tau;          /* damping time constant (s): damping = local rate * tau on every axis */
    double step;         /* current communication step (s); 0 = static (no damping) */
    double hist[6];      /* deflection (d, psi) at the last accepted step */
    double fric[2];      /* Dahl friction on the translational / rotational axes: Coulomb level (N, N.m); 0 none */
    double fric_rate[2]; /* its initial (stick) rate (N/m, N.m/rad) */
    double fric_n[6];    /* friction force per axis at the last accepted step */
    double q_eval[6];    /* deflection (d, psi) at the last call with want_results (see kc_sys_residual) */
    double memo_R[9];    /* body i's rotation when axes_i was computed (a memo: used only while R_i equals it bit */
    double axes_i[9];    /* for bit, e.g. the held body on every evaluation): R_i frame_i, the axes in the world */
    /* Friction (Dahl): committed state at the last accepted step. */
    double slide_n;      /* slide coordinate (m) */
    double force_n;      /* friction force (N), + opposing an increase of the slide coordinate */
    /* Switches and drives. */
    int brake_on;        /* tyre: wheel spin locked (else no longitudinal pad force) */
    int mode;            /* rack drive: steering mode */
    double input[4];     /* rack drive: handwheel angle, handwheel torque, assist on, locked slide */
    double force_max;    /* rack drive: the assist's limit (N); its travel stops are `bump` (steering.h) */
    /* Results at the last call of kc_element_eval with want_results: kc_sys_residual asks for them, so after a
 * solve they belong to the accepted state, whose residual is always the last one evaluated. */
    double force;   /* spring: tension of the spring alone (N); torsion: torque (N.m); tyre: Fz (N); joints: |force| */
    double stop_force; /* spring: tension of its stops (N, < 0 on the bump stop) */
    double length;  /* spring: length (m); torsion: twist (rad); tyre: deflection (m) */
    double point[3];/* tyre: contact point (world) */
    double f_i[3];  /* tie rods (spring or distance joint): the force on body i (world, N), e.g. the rack force */
    char name[KC_NAME_LEN];
} KcElement;

/* Adds force F applied at world point x to the wrench slot w (force, moment about p). */
void kc_wrench_add(double w[6], const double p[3], const double x[3], const double F[3]);

/* Coordinate of point rj of body j along the line of body i through ri along ai; also gives the
 * line's direction a and the point x_j (world). */
double kc_element_slide(const KcElement *e, const KcBody *bi, const KcBody *bj, double a[3], double xj[3]);

/* Smooth one-sided stop force for penetration d: 0 for d <= 0, k d^2 / (2 w) up to w, then linear. */
double kc_stop_force(double d, double k, double w);

#endif
