/* linalg.h -- 3-vectors, 3x3 rotations and a dense LU solver that allocates nothing. */
#ifndef KC_LINALG_H
#define KC_LINALG_H

#define KC_PI 3.14159265358979323846

/* Row-major 3x3 matrices: m[3*i + j]. */
void v3_set(double out[3], double x, double y, double z);
void v3_copy(double out[3], const double a[3]);
void v3_add(double out[3], const double a[3], const double b[3]);
void v3_sub(double out[3], const double a[3], const double b[3]);
void v3_scale(double out[3], const double a[3], double s);
void v3_axpy(double out[3], double s, const double a[3]); /* out += s*a */
double v3_dot(const double a[3], const double b[3]);
void v3_cross(double out[3], const double a[3], const double b[3]);
double v3_norm(const double a[3]);
double v3_dist(const double a[3], const double b[3]);
int v3_normalize(double out[3], const double a[3]); /* -1 if |a| is zero */

void m3_identity(double m[9]);
void m3_mul(double out[9], const double a[9], const double b[9]);
void m3_mul_vec(double out[3], const double m[9], const double v[3]);
void m3_tmul_vec(double out[3], const double m[9], const double v[3]); /* m^T v */
void m3_transpose(double out[9], const double m[9]);
void m3_rot_x(double m[9], double angle);
void m3_rot_y(double m[9], double angle);
void m3_rot_z(double m[9], double angle);
/* Rotation matrix of a rotation vector (Rodrigues). */
void m3_exp(double m[9], const double theta[3]);
/* Rotation vector of a rotation matrix (inverse of m3_exp for angles below pi). */
void m3_log(double theta[3], const double m[9]);
/* Re-orthonormalise a rotation matrix that has drifted (Gram-Schmidt on rows). */
void m3_orthonormalize(double m[9]);

/* Dense LU with partial pivoting, in place, row-major n x n with leading dimension ld.
 * Returns -1 on success or the 0-based column of the first zero (or negligible) pivot. */
int lu_factor(double *a, int n, int ld, int *piv);
/* Solves A x = b in place (b becomes x) with factors from lu_factor. */
void lu_solve(const double *lu, int n, int ld, const int *piv, double *b);

#endif
