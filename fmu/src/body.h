/* body.h -- rigid bodies of the quasi-static multibody system and their coordinates. */
#ifndef KC_BODY_H
#define KC_BODY_H

#define KC_NAME_LEN 32

typedef enum {
    KC_BODY_FIXED = 0, /* ground: no coordinates */
    KC_BODY_FREE = 1,  /* 6 coordinates: position increment and small rotation vector (spatial) */
    KC_BODY_TABLE = 2  /* the rig table with the clamped vehicle body: bounce, roll, pitch */
} KcBodyKind;

/* A rigid body. Pose: world = R * local + p; p is the reference point (moments are about it).
 * Free bodies never store angles: their orientation is updated by R <- exp([dtheta]) R.
 * The table is a gimbal by construction, so its three rig coordinates are the table's own. */
typedef struct KcBody {
    int kind;
    double p[3];
    double R[9];
    double q[3];      /* table only: z (m), roll (rad), pitch (rad) from the design pose */
    double centre[3]; /* table only: rig centre (design), the point the table rotates about */
    int dof[6];       /* global unknown index per coordinate, or -1 when prescribed */
    char name[KC_NAME_LEN]; /* last: messages only (the pose and unknowns the evaluations read come first) */
} KcBody;

int kc_body_ncoord(const KcBody *b);
/* Whether any coordinate of b is an unknown (numbered): a free body's six come together, the table's first three
 * are its only ones; the ground and a held table have none, and no equation reads the loads on them. */
static inline int kc_body_has_unknowns(const KcBody *b) { return b->dof[0] >= 0 || b->dof[1] >= 0 || b->dof[2] >= 0; }
/* Table pose from q: rotation Ry(pitch) Rx(roll) about the rig centre, then bounce along z. */
void kc_body_table_pose(KcBody *b);
/* Moves coordinate k by delta. */
void kc_body_move(KcBody *b, int k, double delta);
/* Generalised forces of the wrench (force F and moment M about p) on the body's coordinates. */
void kc_body_genforce(const KcBody *b, const double F[3], const double M[3], double out[6]);
void kc_body_point(const KcBody *b, const double local[3], double world[3]);
/* Short name of coordinate k ("force z", "roll moment") for messages. */
const char *kc_body_coord_name(const KcBody *b, int k);

#endif
