/* element.h -- the dispatcher above the element kinds: evaluates, numbers and commits any element by its kind.
 * What an element is, and the helpers the kinds share, are beneath the kinds in element_common.h. */
#ifndef KC_ELEMENT_H
#define KC_ELEMENT_H

#include "curve.h"
#include "element_common.h"

struct KcSystem;

/* Wrench of element e on body i (w[0..5]: force, moment about p_i) and body j (w[6..11]).
 * For joints the wrench is that of the multipliers in e->lambda, and g (when not null)
 * receives the e->rows constraint values. A bushing leaves its wrench on body i zero when that body has no
 * unknowns (kc_body_has_unknowns: the ground, a held table), which no equation reads. */
void kc_element_eval(KcElement *e, const struct KcSystem *s, double w[12], double *g, int want_results);
/* The same on the system's bodies and force-deflection tables given (a loop over the elements reads their
 * addresses once). */
void kc_element_eval_on(KcElement *e, const KcBody *bodies, const KcCurve *curves, double w[12], double *g,
                        int want_results);

/* Number of constraint rows of an element kind. */
int kc_element_rows(int kind);

/* After an accepted step: elements with history (friction) take the accepted state as committed, from
 * the results of its residual's evaluation (kc_sys_residual). */
void kc_element_commit(KcElement *e);

#endif
