/* Free-form deformation (DESIGN.md section 7): a trivariate Bernstein or
 * clamped B-spline lattice. The basis is the twin of cgrid_ffd_basis1d in
 * host/ffd.c (same recurrences, same order of operations). */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

#define FFD_MAX_CP 64 /* control points per axis */

inline void basis1d(int basis, int n, int p, double t, double *b) {
  if (basis == 0) { /* Bernstein of degree n-1 by the de Casteljau recurrence */
    b[0] = 1.0;
    for (int d = 1; d < n; d++) {
      b[d] = t * b[d - 1];
      for (int i = d - 1; i > 0; i--) b[i] = (1.0 - t) * b[i] + t * b[i - 1];
      b[0] = (1.0 - t) * b[0];
    }
    return;
  }
  /* clamped uniform B-spline (The NURBS Book, A2.2): knots U_a = 0 for
   * a <= p, 1 for a >= n, (a-p)/(n-p) between */
  int m = n - p, span = p + (int)(t * m);
  if (span > n - 1) span = n - 1;
  if (span < p) span = p;
  double N[FFD_MAX_CP], left[FFD_MAX_CP], right[FFD_MAX_CP];
  N[0] = 1.0;
  for (int j = 1; j <= p; j++) {
    int a = span + 1 - j, c = span + j;
    double ua = a <= p ? 0.0 : a >= n ? 1.0 : (double)(a - p) / m;
    double uc = c <= p ? 0.0 : c >= n ? 1.0 : (double)(c - p) / m;
    left[j] = t - ua;
    right[j] = uc - t;
    double saved = 0.0;
    for (int r = 0; r < j; r++) {
      double tmp = N[r] / (right[r + 1] + left[j - r]);
      N[r] = saved + right[r + 1] * tmp;
      saved = left[j - r] * tmp;
    }
    N[j] = saved;
  }
  for (int q = 0; q < n; q++) b[q] = 0.0;
  for (int r = 0; r <= p; r++) b[span - p + r] = N[r];
}

/* x_out = x_in + sum_ijk Bx_i By_j Bz_k P_ijk, control point (i,j,k) at
 * ((i*n1 + j)*n2 + k). */
__kernel void ffd_apply(const uint npts, const int n0, const int n1, const int n2,
                        const int basis, const int degree, __global const double *u,
                        __global const int *in, __global const double *P,
                        __global const double *x_in, __global double *x_out) {
  uint p = get_global_id(0);
  if (p >= npts) return;
  double acc[3] = {0.0, 0.0, 0.0};
  if (in[p]) {
    double bx[FFD_MAX_CP], by[FFD_MAX_CP], bz[FFD_MAX_CP];
    basis1d(basis, n0, degree < n0 ? degree : n0 - 1, u[3 * p], bx);
    basis1d(basis, n1, degree < n1 ? degree : n1 - 1, u[3 * p + 1], by);
    basis1d(basis, n2, degree < n2 ? degree : n2 - 1, u[3 * p + 2], bz);
    for (int i = 0; i < n0; i++)
      for (int j = 0; j < n1; j++) {
        double wij = bx[i] * by[j];
        for (int k = 0; k < n2; k++) {
          double w = wij * bz[k];
          __global const double *q = P + 3 * (size_t)((i * n1 + j) * n2 + k);
          acc[0] += w * q[0];
          acc[1] += w * q[1];
          acc[2] += w * q[2];
        }
      }
  }
  for (int c = 0; c < 3; c++) x_out[3 * p + c] = x_in[3 * p + c] + acc[c];
}

/* G[cp*3+c] = sum over inside points in ascending order of B_cp(u_p) s_pc:
 * a gather per control point, so no atomics and the same bits every run. */
__kernel void ffd_apply_t(const uint npts, const int n0, const int n1, const int n2,
                          const int basis, const int degree, __global const double *u,
                          __global const int *in, __global const double *s,
                          __global double *G) {
  int cp = get_global_id(0);
  if (cp >= n0 * n1 * n2) return;
  int i = cp / (n1 * n2), j = (cp / n2) % n1, k = cp % n2;
  double acc[3] = {0.0, 0.0, 0.0}, bx[FFD_MAX_CP], by[FFD_MAX_CP], bz[FFD_MAX_CP];
  for (uint p = 0; p < npts; p++) {
    if (!in[p]) continue;
    basis1d(basis, n0, degree < n0 ? degree : n0 - 1, u[3 * p], bx);
    basis1d(basis, n1, degree < n1 ? degree : n1 - 1, u[3 * p + 1], by);
    basis1d(basis, n2, degree < n2 ? degree : n2 - 1, u[3 * p + 2], bz);
    double w = bx[i] * by[j] * bz[k];
    for (int c = 0; c < 3; c++) acc[c] += w * s[3 * p + c];
  }
  for (int c = 0; c < 3; c++) G[3 * cp + c] = acc[c];
}
