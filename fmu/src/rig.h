/* rig.h -- the virtual rig around the vehicle: table modes, set-up references, axes. */
#ifndef KC_RIG_H
#define KC_RIG_H

#include "model_api.h"
#include "vehicle_model.h"

enum { KC_TABLE_RELEASED = 0, KC_TABLE_POSITION = 1, KC_TABLE_CONTROLLED = 2 };
enum { KC_CTRL_PI = 0, KC_CTRL_IDEAL = 1 };

/* A table DOF in this mode, with this controller kind, is run by the PI controller. */
static inline int kc_table_dof_pi(int mode, int ctrl_kind)
{
    return mode == KC_TABLE_CONTROLLED && ctrl_kind == KC_CTRL_PI;
}

typedef struct KcRig {
    int mode[3];              /* table bounce, roll, pitch: KC_TABLE_* */
    int ctrl_kind;            /* KC_CTRL_PI or KC_CTRL_IDEAL for controlled DOFs */
    int ctrl_ref_prev;        /* last seen value of ctrl_reference_set */
    double q_cmd[3];          /* PI: commanded table coordinates */
    double e_prev[3];         /* PI: DOF errors at the previous update */
    double lever[3];          /* table travel at the wheels per unit DOF: 1, half track, half wheelbase */
    double pad_ref[KC_NCORNER][3]; /* pad x, y (rig frame) and yaw at set-up */
    int locked;               /* coord_system_set has risen */
    int coord_prev;           /* last seen value of coord_system_set */
    double q_ref[3];          /* table reference pose (from the design pose) */
    /* Axes. Ground axes: level (z normal to the pads), origin on the ground centred between the
     * contact points; floating until set-up, then fixed. Vehicle axes: equal to the ground axes at
     * set-up and carried by the body afterwards (origin and orientation stored in body axes). */
    double origin_body[3];    /* vehicle-axes origin in body axes */
    double body_R_lock[9];    /* body orientation at set-up */
    double ground_origin[3];  /* ground-axes origin, rig frame (= vehicle-file design frame) */
    /* Set-up references. */
    double wc_ref[KC_NCORNER][3];
    double fz_ref[KC_NCORNER];
    double carrier_ref[KC_NCORNER][9]; /* carrier orientation in vehicle axes */
} KcRig;

/* Free-coordinate mask of the table from its modes (bit set = unknown): released DOFs and, with the
 * ideal controller, controlled ones. */
int kc_rig_free_mask(const KcRig *rig);
/* Reads the rig inputs (table modes, controller, pads, tyre mode, hub loads, control matrix) into
 * the rig and the model's elements. Returns 1 when the set of unknowns changed. */
int kc_rig_read_inputs(KcRig *rig, KcVehicleModel *vm, const KcValues *v);
/* PI controller: one update of the commanded table coordinates from the current state. */
void kc_rig_pi_update(KcRig *rig, KcVehicleModel *vm, const KcValues *v, double h);
/* Stores the control references (corner loads and wheel travels) from the current state. */
void kc_rig_store_control_references(KcRig *rig, KcVehicleModel *vm);
/* Sets the prescribed table coordinates from the inputs. */
void kc_rig_apply_table(const KcRig *rig, KcVehicleModel *vm, const KcValues *v);
/* Stores the set-up references from the current state; lock = 1 also freezes the axes. */
void kc_rig_store_references(KcRig *rig, KcVehicleModel *vm, int lock);
/* Vehicle axes at the current state (origin in the rig frame, orientation: columns = axes) and the
 * ground-axes origin (rig frame; ground axes are parallel to it). */
void kc_rig_axes(const KcRig *rig, const KcVehicleModel *vm, double origin[3], double Rv[9], double ground[3]);
/* Writes every output variable from the current (converged) state. */
void kc_rig_outputs(const KcRig *rig, KcVehicleModel *vm, KcValues *v);

#endif
