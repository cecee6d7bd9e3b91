/* Smoothing kernels (DESIGN.md section 4): the same arithmetic, in the
 * same order, as host/backend_ref.c. Indices are 32-bit: buffers are
 * limited to 2^32 values (checked on the host). */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* Axis-end kinds, two bits per end in face order (imin, imax, jmin, ...):
 * 0 Dirichlet, 1 Neumann (mirror), 2 periodic (wrap). */
inline int end_kind(int ends, int e) { return (ends >> (2 * e)) & 3; }

/* Index of the neighbour along axis a of coordinate x in [0, n). Only
 * called for unknown nodes, which never sit on a Dirichlet end. */
inline int step(int x, int n, int side, int ends, int a) {
  if (side == 0) {
    if (x > 0) return x - 1;
    return end_kind(ends, 2 * a) == 2 ? n - 1 : 1;
  }
  if (x < n - 1) return x + 1;
  return end_kind(ends, 2 * a + 1) == 2 ? 0 : n - 2;
}

inline size_t neighbor(int d, int i, int j, int k, int n0, int n1, int n2, int ends) {
  int a = d >> 1, side = d & 1;
  if (a == 0) i = step(i, n0, side, ends, 0);
  else if (a == 1) j = step(j, n1, side, ends, 1);
  else k = step(k, n2, side, ends, 2);
  return (size_t)i + (size_t)n0 * ((size_t)j + (size_t)n1 * (size_t)k);
}

/* One work-item per node, looping over the right-hand sides: the stencil
 * (neighbour indices, weights) is found once per node and reused for every
 * rhs, and with node_major the inner loop reads contiguous memory.
 * node_major != 0: u[node*nrhs + q]; else u[q*nnodes + node]. */
/* color -1: every node (Jacobi); 0/1: red-black SOR half-sweep, only nodes
 * with (i+j+k)%2 == color, relaxed by omega; the others are copied. */
__kernel void jacobi(const int dim, const int n0, const int n1, const int n2, const int ends,
                     const int nrhs, const int node_major, __global const uchar *mask,
                     __global const double *w, __global const double *u, __global double *v,
                     const int color, const double omega, __global const double *src,
                     const int has_src) {
  uint node = get_global_id(0), nn = (uint)n0 * n1 * n2;
  if (node >= nn) return;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  int i = node % n0, j = (node / n0) % n1, k = node / ((uint)n0 * n1), nd = 2 * dim;
  if (mask[node] || (color >= 0 && ((i + j + k) & 1) != color)) {
    for (int q = 0; q < nrhs; q++) v[node * sn + q * sr] = u[node * sn + q * sr];
    return;
  }
  uint nb[6];
  double wn[6];
  for (int d = 0; d < nd; d++) {
    nb[d] = (uint)neighbor(d, i, j, k, n0, n1, n2, ends) * sn;
    wn[d] = w[node * nd + d];
  }
  for (int q = 0; q < nrhs; q++) {
    uint off = q * sr;
    double acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    if (color >= 0) {
      double old = u[node * sn + off];
      acc = old + omega * (acc - old);
    }
    v[node * sn + off] = acc;
  }
}

/* Partial sums of squared residuals for rhs q over the nodes
 * chunk, chunk+nchunk, ...: part[q*nchunk + chunk] (residual) and
 * part0[...] (residual at a zero interior start). Fixed order: the same
 * bits on every run. */
__kernel void residual(const int dim, const int n0, const int n1, const int n2, const int ends,
                       const int nrhs, const int node_major, const int nchunk,
                       __global const uchar *mask, __global const double *w,
                       __global const double *u, __global double *part,
                       __global double *part0, __global const double *src, const int has_src) {
  size_t gid = get_global_id(0);
  if (gid >= (size_t)nrhs * nchunk) return;
  size_t q = gid / nchunk, chunk = gid % nchunk, nn = (size_t)n0 * n1 * n2;
  size_t sn = node_major ? (size_t)nrhs : 1, sr = node_major ? 1 : nn;
  int nd = 2 * dim;
  double s = 0.0, s0 = 0.0;
  for (size_t node = chunk; node < nn; node += nchunk) {
    if (mask[node]) continue;
    int i = node % n0, j = (node / n0) % n1, k = node / ((size_t)n0 * n1);
    double acc = 0.0, acc0 = 0.0;
    for (int d = 0; d < nd; d++) {
      size_t nb = neighbor(d, i, j, k, n0, n1, n2, ends);
      double un = u[nb * sn + q * sr];
      acc += w[node * nd + d] * un;
      if (mask[nb]) acc0 += w[node * nd + d] * un;
    }
    if (has_src) {
      acc += src[node * sn + q * sr];
      acc0 += src[node * sn + q * sr];
    }
    double r = acc - u[node * sn + q * sr];
    s += r * r;
    s0 += acc0 * acc0;
  }
  part[gid] = s;
  part0[gid] = s0;
}

/* Multigrid (host/smooth_mg.c; the reference is host/backend_ref.c). */
/* res = diag * (stencil sum + source - u) at unknown nodes, 0 elsewhere. */
__kernel void mg_residual(const int dim, const int n0, const int n1, const int n2, const int ends,
                          const int nrhs, const int node_major, __global const uchar *mask,
                          __global const double *w, __global const double *u,
                          __global const double *src, const int has_src,
                          __global const double *diag, __global double *res) {
  uint node = get_global_id(0), nn = (uint)n0 * n1 * n2;
  if (node >= nn) return;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  if (mask[node]) {
    for (int q = 0; q < nrhs; q++) res[node * sn + q * sr] = 0.0;
    return;
  }
  int i = node % n0, j = (node / n0) % n1, k = node / ((uint)n0 * n1), nd = 2 * dim;
  uint nb[6];
  double wn[6];
  for (int d = 0; d < nd; d++) {
    nb[d] = (uint)neighbor(d, i, j, k, n0, n1, n2, ends) * sn;
    wn[d] = w[node * nd + d];
  }
  double dg = diag[node];
  for (int q = 0; q < nrhs; q++) {
    uint off = q * sr;
    double acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    res[node * sn + off] = dg * (acc - u[node * sn + off]);
  }
}

/* Coarse node: source = weighted mean of the fine residuals / diag, state 0. */
__kernel void mg_restrict(const int f0, const int f1, const int f2, const int c0, const int c1,
                          const int c2, const int nrhs, const int node_major,
                          __global const uchar *cmask, __global const double *cdiag,
                          __global const int *ri, __global const double *rw,
                          __global const double *res, __global double *csrc,
                          __global double *cu) {
  uint cn = get_global_id(0), cnn = (uint)c0 * c1 * c2, fnn = (uint)f0 * f1 * f2;
  if (cn >= cnn) return;
  uint csn = node_major ? (uint)nrhs : 1u, csr = node_major ? 1u : cnn;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : fnn;
  int I = cn % c0, J = (cn / c0) % c1, K = cn / ((uint)c0 * c1);
  int oi = 3 * I, oj = 3 * (c0 + J), ok = 3 * (c0 + c1 + K);
  for (int q = 0; q < nrhs; q++) {
    double acc = 0.0;
    if (!cmask[cn])
      for (int kk = 0; kk < 3; kk++) {
        int k = ri[ok + kk];
        if (k < 0) continue;
        for (int jj = 0; jj < 3; jj++) {
          int j = ri[oj + jj];
          if (j < 0) continue;
          for (int ii = 0; ii < 3; ii++) {
            int i = ri[oi + ii];
            if (i < 0) continue;
            double wt = rw[oi + ii] * rw[oj + jj] * rw[ok + kk];
            uint fn = (uint)i + (uint)f0 * ((uint)j + (uint)f1 * (uint)k);
            acc += wt * res[fn * sn + q * sr];
          }
        }
      }
    csrc[cn * csn + q * csr] = acc / cdiag[cn];
    cu[cn * csn + q * csr] = 0.0;
  }
}

/* Fine unknown node: u += multilinear interpolation of the coarse state. */
__kernel void mg_prolong(const int f0, const int f1, const int f2, const int c0, const int c1,
                         const int c2, const int nrhs, const int node_major,
                         __global const uchar *fmask, __global const int *pi,
                         __global const double *pt, __global const double *cu,
                         __global double *u) {
  uint node = get_global_id(0), fnn = (uint)f0 * f1 * f2, cnn = (uint)c0 * c1 * c2;
  if (node >= fnn || fmask[node]) return;
  uint csn = node_major ? (uint)nrhs : 1u, csr = node_major ? 1u : cnn;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : fnn;
  int ijk[3] = {node % f0, (node / f0) % f1, node / ((uint)f0 * f1)};
  int off[3] = {0, f0, f0 + f1};
  uint cn[8];
  double wt[8];
  for (int k = 0; k < 8; k++) {
    int I[3];
    wt[k] = 1.0;
    for (int a = 0; a < 3; a++) {
      int bit = (k >> a) & 1, e = off[a] + ijk[a];
      I[a] = pi[2 * e + bit];
      wt[k] *= bit ? pt[e] : 1.0 - pt[e];
    }
    cn[k] = (uint)I[0] + (uint)c0 * ((uint)I[1] + (uint)c1 * (uint)I[2]);
  }
  for (int q = 0; q < nrhs; q++) {
    double acc = 0.0;
    for (int k = 0; k < 8; k++)
      if (wt[k] != 0.0) acc += wt[k] * cu[cn[k] * csn + q * csr];
    u[node * sn + q * sr] += acc;
  }
}
