/* joint.h -- ideal joints: constraint equations and the wrench of their multipliers. */
#ifndef KC_JOINT_H
#define KC_JOINT_H

#include "element_common.h"

/* Each joint writes its constraint values into g and the wrench G^T lambda (the reaction loads
 * of the multipliers in e->lambda) on both bodies into w. */
void kc_joint_ball(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g);
void kc_joint_inline(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g);
void kc_joint_revolute(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g);
void kc_joint_prismatic(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g);
void kc_joint_distance(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], double *g);

#endif
