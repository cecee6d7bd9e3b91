/* Perturbation field, interpolation to points and the transposes
 * (DESIGN.md section 6). Same arithmetic and summation order as the
 * reference path in host/backend_ref.c, so results agree to rounding and
 * every run gives the same bits. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* field[node*dim+c] = sum_p T[(node*ncol+p)*dim+c] * v[p] */
__kernel void field(const uint nnodes, const int ncol, const int dim, __global const double *T,
                    __global const double *v, __global double *f) {
  uint node = get_global_id(0);
  if (node >= nnodes) return;
  __global const double *t = T + (size_t)node * ncol * dim;
  for (int c = 0; c < dim; c++) {
    double acc = 0.0;
    for (int p = 0; p < ncol; p++) acc += t[p * dim + c] * v[p];
    f[(size_t)node * dim + c] = acc;
  }
}

/* gcol[p] = sum_node sum_c T[(node*ncol+p)*dim+c] * g[node*dim+c],
 * nodes in ascending order. */
__kernel void field_t(const uint nnodes, const int ncol, const int dim, __global const double *T,
                      __global const double *g, __global double *gcol) {
  int p = get_global_id(0);
  if (p >= ncol) return;
  double acc = 0.0;
  for (uint node = 0; node < nnodes; node++)
    for (int c = 0; c < dim; c++)
      acc += T[((size_t)node * ncol + p) * dim + c] * g[(size_t)node * dim + c];
  gcol[p] = acc;
}

inline uint corner_node(int k, uint cell, int dim, int n0, int n1, int n2, int periodic) {
  int nc0 = (periodic & 1) ? n0 : n0 - 1, nc1 = (periodic & 2) ? n1 : n1 - 1;
  int ci = cell % nc0, cj = (cell / nc0) % nc1, ck = cell / ((uint)nc0 * nc1);
  int i = ci + (k & 1), j = cj + ((k >> 1) & 1), kk = dim == 3 ? ck + ((k >> 2) & 1) : 0;
  if (i == n0) i = 0;
  if (j == n1) j = 0;
  if (kk == n2) kk = 0;
  return (uint)i + (uint)n0 * ((uint)j + (uint)n1 * (uint)kk);
}

/* x_out = x_in + sum_corners w_k field[corner_k]; x_out may alias x_in. */
__kernel void interp(const uint npts, const int dim, const int n0, const int n1, const int n2,
                     const int periodic, __global const int *cell, __global const double *xi,
                     __global const double *f, __global const double *x_in,
                     __global double *x_out) {
  uint p = get_global_id(0);
  if (p >= npts) return;
  int c = cell[p];
  double acc[3] = {0.0, 0.0, 0.0};
  if (c >= 0) {
    double t[3] = {xi[p * dim], xi[p * dim + 1], dim == 3 ? xi[p * dim + 2] : 0.0};
    for (int k = 0; k < (1 << dim); k++) {
      double w = 1.0;
      for (int a = 0; a < dim; a++) w *= ((k >> a) & 1) ? t[a] : 1.0 - t[a];
      uint node = corner_node(k, (uint)c, dim, n0, n1, n2, periodic);
      for (int d = 0; d < dim; d++) acc[d] += w * f[(size_t)node * dim + d];
    }
  }
  for (int d = 0; d < dim; d++) x_out[p * dim + d] = x_in[p * dim + d] + acc[d];
}

/* g[node*dim+c] = sum over the node's (point, weight) entries, in
 * ascending point order, of w * u[point*dim+c]: a gather, so no atomics. */
__kernel void interp_t(const uint nnodes, const int dim, __global const uint *ptr,
                       __global const uint *pt, __global const double *tw,
                       __global const double *u, __global double *g) {
  uint node = get_global_id(0);
  if (node >= nnodes) return;
  double acc[3] = {0.0, 0.0, 0.0};
  for (uint e = ptr[node]; e < ptr[node + 1]; e++)
    for (int d = 0; d < dim; d++) acc[d] += tw[e] * u[(size_t)pt[e] * dim + d];
  for (int d = 0; d < dim; d++) g[(size_t)node * dim + d] = acc[d];
}
