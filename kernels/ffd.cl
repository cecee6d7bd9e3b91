/* Free-form deformation (docs/numerics.md section 7): a trivariate Bernstein or
 * clamped B-spline lattice. The host puts kernels/ffd_basis.cl (the 1-D
 * basis, shared with host/ffd.c) in front of this source. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* x_out = x_in + sum_ijk Bx_i By_j Bz_k P_ijk, control point (i,j,k) at
 * ((i*n1 + j)*n2 + k); d0..d2: the degree per axis (B-spline; the host
 * keeps each in 1..n-1). */
__kernel void ffd_apply(const uint npts, const int n0, const int n1, const int n2,
                        const int basis, const int d0, const int d1, const int d2,
                        __global const double *u,
                        __global const int *in, __global const double *P,
                        __global const double *x_in, __global double *x_out) {
  uint p = get_global_id(0);
  if (p >= npts) return;
  double acc[3] = {0.0, 0.0, 0.0};
  if (in[p]) {
    double bx[CGRID_FFD_MAX_CP], by[CGRID_FFD_MAX_CP], bz[CGRID_FFD_MAX_CP];
    cgrid_ffd_basis1d_impl(basis, n0, d0, u[3 * p], bx);
    cgrid_ffd_basis1d_impl(basis, n1, d1, u[3 * p + 1], by);
    cgrid_ffd_basis1d_impl(basis, n2, d2, u[3 * p + 2], bz);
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
                          const int basis, const int d0, const int d1, const int d2,
                          __global const double *u,
                          __global const int *in, __global const double *s, const uint soff,
                          __global double *G) {
  int cp = get_global_id(0);
  s += soff; /* a seed read in place (buf_wrap_read) */
  if (cp >= n0 * n1 * n2) return;
  int i = cp / (n1 * n2), j = (cp / n2) % n1, k = cp % n2;
  double acc[3] = {0.0, 0.0, 0.0}, bx[CGRID_FFD_MAX_CP], by[CGRID_FFD_MAX_CP], bz[CGRID_FFD_MAX_CP];
  for (uint p = 0; p < npts; p++) {
    if (!in[p]) continue;
    cgrid_ffd_basis1d_impl(basis, n0, d0, u[3 * p], bx);
    cgrid_ffd_basis1d_impl(basis, n1, d1, u[3 * p + 1], by);
    cgrid_ffd_basis1d_impl(basis, n2, d2, u[3 * p + 2], bz);
    double w = bx[i] * by[j] * bz[k];
    for (int c = 0; c < 3; c++) acc[c] += w * s[3 * p + c];
  }
  for (int c = 0; c < 3; c++) G[3 * cp + c] = acc[c];
}
