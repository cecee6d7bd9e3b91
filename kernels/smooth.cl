/* Smoothing kernels (DESIGN.md section 4): the same arithmetic, in the
 * same order, as host/backend_ref.c. Indices are 32-bit: buffers are
 * limited to 2^32 values (checked on the host). */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* Axis-end kinds, two bits per end in face order (imin, imax, jmin, ...):
 * 0 Dirichlet, 1 Neumann (mirror), 2 periodic (wrap). */
inline int end_kind(int ends, int e) {
  return (ends >> (2 * e)) & 3;
}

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

__attribute__((always_inline)) inline size_t neighbor(int d, int i, int j, int k, int n0, int n1,
                                                      int n2, int ends) {
  int a = d >> 1, side = d & 1;
  if (a == 0)
    i = step(i, n0, side, ends, 0);
  else if (a == 1)
    j = step(j, n1, side, ends, 1);
  else
    k = step(k, n2, side, ends, 2);
  return (size_t)i + (size_t)n0 * ((size_t)j + (size_t)n1 * (size_t)k);
}

/* Work-items over rows: work-item g takes nodes i in [c*seg, c*seg + seg)
 * of row (j, k), g = c + nch*(j + n1*k). The host picks seg: the whole row
 * on CPU devices (one work-item per row: index arithmetic once per row, a
 * contiguous stream), 1 on GPUs (one node per work-item, coalesced). The
 * body runs once per node with i, j, k and node set; it ends with continue. */
#define FOR_ROW_NODES(n0, n1, n2, seg, step, first)              \
  uint nch_ = ((n0) + (seg)-1) / (seg), gid_ = get_global_id(0); \
  if (gid_ >= nch_ * (uint)(n1) * (uint)(n2)) return;            \
  int j = (gid_ / nch_) % (n1), k = gid_ / (nch_ * (n1));        \
  int ib_ = (gid_ % nch_) * (seg), ie_ = min((n0), ib_ + (seg)); \
  for (int i = ib_ + (first); i < ie_; i += (step))

/* The stencil of unknown node (i,j,k): neighbour offsets (node index times
 * the node stride sn) and weights. */
__attribute__((always_inline)) inline void stencil(int dim, int i, int j, int k, int n0, int n1,
                                                   int n2, int ends, uint node, uint sn,
                                                   __global const double *w, uint *nb, double *wn) {
  if (i > 0 && i < n0 - 1 && j > 0 && j < n1 - 1 && (dim == 2 || (k > 0 && k < n2 - 1))) {
    uint s1 = (uint)n0, s2 = (uint)n0 * n1; /* away from the ends: plain offsets */
    nb[0] = (node - 1) * sn;
    nb[1] = (node + 1) * sn;
    nb[2] = (node - s1) * sn;
    nb[3] = (node + s1) * sn;
    nb[4] = (node - s2) * sn;
    nb[5] = (node + s2) * sn;
  } else
    for (int d = 0; d < 2 * dim; d++) nb[d] = (uint)neighbor(d, i, j, k, n0, n1, n2, ends) * sn;
  for (int d = 0; d < 2 * dim; d++) wn[d] = w[node * 2 * dim + d];
}

/* v = stencil sum of u (+ source), relaxed by omega when relax != 0, for
 * every rhs of one node; u and v may be the same buffer (in-place red-black:
 * the stencil then reads only nodes of the other color). */
__attribute__((always_inline)) inline void relax_node(__global const double *u, __global double *v,
                                                      uint node, uint sn, uint sr, int nrhs,
                                                      int node_major, const uint *nb,
                                                      const double *wn, int nd,
                                                      __global const double *src, int has_src,
                                                      int relax, double omega) {
  int q = 0;
  if (node_major) /* four rhs at a time: vector loads of contiguous values */
    for (; q + 4 <= nrhs; q += 4) {
      double4 acc = (double4)(0.0);
      for (int d = 0; d < nd; d++) acc += wn[d] * vload4(0, u + nb[d] + q);
      if (has_src) acc += vload4(0, src + node * sn + q);
      if (relax) {
        double4 old = vload4(0, u + node * sn + q);
        acc = old + omega * (acc - old);
      }
      vstore4(acc, 0, v + node * sn + q);
    }
  for (; q < nrhs; q++) {
    uint off = q * sr;
    double acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    if (relax) {
      double old = u[node * sn + off];
      acc = old + omega * (acc - old);
    }
    v[node * sn + off] = acc;
  }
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
                     const int has_src, const int seg) {
  uint nn = (uint)n0 * n1 * n2, sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  int nd = 2 * dim;
  FOR_ROW_NODES(n0, n1, n2, seg, 1, 0) {
    uint node = (uint)i + (uint)n0 * ((uint)j + (uint)n1 * k);
    if (mask[node] || (color >= 0 && ((i + j + k) & 1) != color)) {
      int q = 0;
      if (node_major)
        for (; q + 4 <= nrhs; q += 4) vstore4(vload4(0, u + node * sn + q), 0, v + node * sn + q);
      for (; q < nrhs; q++) v[node * sn + q * sr] = u[node * sn + q * sr];
      continue;
    }
    uint nb[6];
    double wn[6];
    stencil(dim, i, j, k, n0, n1, n2, ends, node, sn, w, nb, wn);
    relax_node(u, v, node, sn, sr, nrhs, node_major, nb, wn, nd, src, has_src, color >= 0, omega);
  }
}

/* Red-black half-sweep in place: only nodes with (i+j+k)%2 == color, which
 * read only nodes of the other color, so the result is the one of the
 * two-buffer pass above (used where no periodic axis has odd length). */
__kernel void rb_sweep(const int dim, const int n0, const int n1, const int n2, const int ends,
                       const int nrhs, const int node_major, __global const uchar *mask,
                       __global const double *w, __global double *u, const int color,
                       const double omega, __global const double *src, const int has_src,
                       const int seg) {
  uint nn = (uint)n0 * n1 * n2, sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  /* seg is even: a segment starts at even i, its nodes of this color at
   * i = start + (color + j + k) % 2, every other one */
  FOR_ROW_NODES(n0, n1, n2, seg, 2, (color + j + k) & 1) {
    uint node = (uint)i + (uint)n0 * ((uint)j + (uint)n1 * k);
    if (mask[node]) continue;
    uint nb[6];
    double wn[6];
    stencil(dim, i, j, k, n0, n1, n2, ends, node, sn, w, nb, wn);
    relax_node(u, u, node, sn, sr, nrhs, node_major, nb, wn, 2 * dim, src, has_src, 1, omega);
  }
}

/* Squared residual of every (node, rhs) in rr and the squared residual at a
 * zero interior start in rr0 (0 at Dirichlet nodes), in the state's layout;
 * residual_sum then adds them up by node blocks. */
__attribute__((always_inline)) inline void residual_node(
    const int dim, const int n0, const int n1, const int n2, const int ends, const int nrhs,
    const int node_major, __global const uchar *mask, __global const double *w,
    __global const double *u, __global const double *src, const int has_src, __global double *rr,
    __global double *rr0, const int want0, int i, int j, int k, uint node) {
  uint nn = (uint)n0 * n1 * n2, sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  int q = 0, nd = 2 * dim;
  if (mask[node]) {
    for (; q < nrhs; q++) rr[node * sn + q * sr] = 0.0;
    for (q = 0; q < nrhs && want0; q++) rr0[node * sn + q * sr] = 0.0;
    return;
  }
  uint nb[6];
  double wn[6], wd[6];
  for (int d = 0; d < nd; d++) {
    nb[d] = (uint)neighbor(d, i, j, k, n0, n1, n2, ends);
    wn[d] = w[node * nd + d];
    wd[d] = mask[nb[d]] ? wn[d] : 0.0; /* the Dirichlet neighbours only */
    nb[d] *= sn;
  }
  if (node_major)
    for (; q + 4 <= nrhs; q += 4) {
      double4 acc = (double4)(0.0), acc0 = (double4)(0.0);
      for (int d = 0; d < nd; d++) {
        double4 un = vload4(0, u + nb[d] + q);
        acc += wn[d] * un;
        acc0 += wd[d] * un;
      }
      if (has_src) {
        double4 f = vload4(0, src + node * sn + q);
        acc += f;
        acc0 += f;
      }
      double4 r = acc - vload4(0, u + node * sn + q);
      vstore4(r * r, 0, rr + node * sn + q);
      if (want0) vstore4(acc0 * acc0, 0, rr0 + node * sn + q);
    }
  for (; q < nrhs; q++) {
    uint at = node * sn + q * sr;
    double acc = 0.0, acc0 = 0.0;
    for (int d = 0; d < nd; d++) {
      double un = u[nb[d] + q * sr];
      acc += wn[d] * un;
      acc0 += wd[d] * un;
    }
    if (has_src) {
      acc += src[at];
      acc0 += src[at];
    }
    double r = acc - u[at];
    rr[at] = r * r;
    if (want0) rr0[at] = acc0 * acc0;
  }
}

__kernel void residual(const int dim, const int n0, const int n1, const int n2, const int ends,
                       const int nrhs, const int node_major, __global const uchar *mask,
                       __global const double *w, __global const double *u,
                       __global const double *src, const int has_src, __global double *rr,
                       __global double *rr0, const int want0, const int seg) {
  FOR_ROW_NODES(n0, n1, n2, seg, 1, 0) {
    uint node = (uint)i + (uint)n0 * ((uint)j + (uint)n1 * k);
    residual_node(dim, n0, n1, n2, ends, nrhs, node_major, mask, w, u, src, has_src, rr, rr0, want0,
                  i, j, k, node);
  }
}

/* part[q*nblk + blk] = sum of rr over the nodes of block blk, in order
 * (likewise part0 from rr0). Work-item (q, blk). */
__kernel void residual_sum(const int nrhs, const uint nn, const int node_major, const int nblk,
                           __global const double *rr, __global const double *rr0,
                           __global double *part, __global double *part0, const int want0) {
  uint q = get_global_id(0), blk = get_global_id(1);
  if (q >= (uint)nrhs || blk >= (uint)nblk) return;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  uint bs = (nn + nblk - 1) / nblk, lo = blk * bs, hi = min(nn, lo + bs);
  double a = 0.0, b = 0.0;
  for (uint node = lo; node < hi; node++) a += rr[node * sn + q * sr];
  for (uint node = lo; node < hi && want0; node++) b += rr0[node * sn + q * sr];
  part[q * nblk + blk] = a;
  part0[q * nblk + blk] = b;
}

/* Multigrid (host/smooth_mg.c; the reference is host/backend_ref.c). */
/* res = diag * (stencil sum + source - u) at unknown nodes, 0 elsewhere. */
__attribute__((always_inline)) inline void mg_residual_node(
    const int dim, const int n0, const int n1, const int n2, const int ends, const int nrhs,
    const int node_major, __global const uchar *mask, __global const double *w,
    __global const double *u, __global const double *src, const int has_src,
    __global const double *diag, __global double *res, int i, int j, int k, uint node) {
  uint nn = (uint)n0 * n1 * n2, sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  if (mask[node]) {
    for (int q = 0; q < nrhs; q++) res[node * sn + q * sr] = 0.0;
    return;
  }
  int nd = 2 * dim;
  uint nb[6];
  double wn[6];
  stencil(dim, i, j, k, n0, n1, n2, ends, node, sn, w, nb, wn);
  double dg = diag[node];
  int q = 0;
  if (node_major)
    for (; q + 4 <= nrhs; q += 4) {
      double4 acc = (double4)(0.0);
      for (int d = 0; d < nd; d++) acc += wn[d] * vload4(0, u + nb[d] + q);
      if (has_src) acc += vload4(0, src + node * sn + q);
      vstore4(dg * (acc - vload4(0, u + node * sn + q)), 0, res + node * sn + q);
    }
  for (; q < nrhs; q++) {
    uint off = q * sr;
    double acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    res[node * sn + off] = dg * (acc - u[node * sn + off]);
  }
}

__kernel void mg_residual(const int dim, const int n0, const int n1, const int n2, const int ends,
                          const int nrhs, const int node_major, __global const uchar *mask,
                          __global const double *w, __global const double *u,
                          __global const double *src, const int has_src,
                          __global const double *diag, __global double *res, const int seg) {
  FOR_ROW_NODES(n0, n1, n2, seg, 1, 0) {
    uint node = (uint)i + (uint)n0 * ((uint)j + (uint)n1 * k);
    mg_residual_node(dim, n0, n1, n2, ends, nrhs, node_major, mask, w, u, src, has_src, diag, res,
                     i, j, k, node);
  }
}

/* Coarse node: source = weighted mean of the fine residuals / diag, state 0. */
__attribute__((always_inline)) inline void mg_restrict_node(
    const int f0, const int f1, const int f2, const int c0, const int c1, const int c2,
    const int nrhs, const int node_major, __global const uchar *cmask, __global const double *cdiag,
    __global const int *ri, __global const double *rw, __global const double *res,
    __global double *csrc, __global double *cu, int I, int J, int K, uint cn) {
  uint cnn = (uint)c0 * c1 * c2, fnn = (uint)f0 * f1 * f2;
  uint csn = node_major ? (uint)nrhs : 1u, csr = node_major ? 1u : cnn;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : fnn;
  int oi = 3 * I, oj = 3 * (c0 + J), ok = 3 * (c0 + c1 + K);
  uint fn[27];
  double wt[27];
  int m = 0;
  if (!cmask[cn])
    for (int kk = 0; kk < 3; kk++)
      for (int jj = 0; jj < 3; jj++)
        for (int ii = 0; ii < 3; ii++) {
          int i = ri[oi + ii], j = ri[oj + jj], k = ri[ok + kk];
          if (i < 0 || j < 0 || k < 0) continue;
          wt[m] = rw[oi + ii] * rw[oj + jj] * rw[ok + kk];
          fn[m++] = ((uint)i + (uint)f0 * ((uint)j + (uint)f1 * (uint)k)) * sn;
        }
  double inv = 1.0 / cdiag[cn];
  int q = 0;
  if (node_major)
    for (; q + 4 <= nrhs; q += 4) {
      double4 acc = (double4)(0.0);
      for (int e = 0; e < m; e++) acc += wt[e] * vload4(0, res + fn[e] + q);
      vstore4(acc * inv, 0, csrc + cn * csn + q);
      vstore4((double4)(0.0), 0, cu + cn * csn + q);
    }
  for (; q < nrhs; q++) {
    double acc = 0.0;
    for (int e = 0; e < m; e++) acc += wt[e] * res[fn[e] + q * sr];
    csrc[cn * csn + q * csr] = acc * inv;
    cu[cn * csn + q * csr] = 0.0;
  }
}

__kernel void mg_restrict(const int f0, const int f1, const int f2, const int c0, const int c1,
                          const int c2, const int nrhs, const int node_major,
                          __global const uchar *cmask, __global const double *cdiag,
                          __global const int *ri, __global const double *rw,
                          __global const double *res, __global double *csrc, __global double *cu,
                          const int seg) {
  FOR_ROW_NODES(c0, c1, c2, seg, 1, 0) {
    uint node = (uint)i + (uint)c0 * ((uint)j + (uint)c1 * k);
    mg_restrict_node(f0, f1, f2, c0, c1, c2, nrhs, node_major, cmask, cdiag, ri, rw, res, csrc, cu,
                     i, j, k, node);
  }
}

/* Fine unknown node: u += multilinear interpolation of the coarse state. */
__attribute__((always_inline)) inline void mg_prolong_node(
    const int f0, const int f1, const int f2, const int c0, const int c1, const int c2,
    const int nrhs, const int node_major, __global const uchar *fmask, __global const int *pi,
    __global const double *pt, __global const double *cu, __global double *u, int i, int j, int k,
    uint node) {
  uint fnn = (uint)f0 * f1 * f2, cnn = (uint)c0 * c1 * c2;
  if (fmask[node]) return;
  uint csn = node_major ? (uint)nrhs : 1u, csr = node_major ? 1u : cnn;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : fnn;
  int ijk[3] = {i, j, k};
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
  int m = 0;
  for (int k = 0; k < 8; k++) /* the corners that carry weight, in bit order */
    if (wt[k] != 0.0) {
      wt[m] = wt[k];
      cn[m++] = cn[k] * csn;
    }
  int q = 0;
  if (node_major)
    for (; q + 4 <= nrhs; q += 4) {
      double4 acc = (double4)(0.0);
      for (int e = 0; e < m; e++) acc += wt[e] * vload4(0, cu + cn[e] + q);
      vstore4(vload4(0, u + node * sn + q) + acc, 0, u + node * sn + q);
    }
  for (; q < nrhs; q++) {
    double acc = 0.0;
    for (int e = 0; e < m; e++) acc += wt[e] * cu[cn[e] + q * csr];
    u[node * sn + q * sr] += acc;
  }
}

__kernel void mg_prolong(const int f0, const int f1, const int f2, const int c0, const int c1,
                         const int c2, const int nrhs, const int node_major,
                         __global const uchar *fmask, __global const int *pi,
                         __global const double *pt, __global const double *cu, __global double *u,
                         const int seg) {
  FOR_ROW_NODES(f0, f1, f2, seg, 1, 0) {
    uint node = (uint)i + (uint)f0 * ((uint)j + (uint)f1 * k);
    mg_prolong_node(f0, f1, f2, c0, c1, c2, nrhs, node_major, fmask, pi, pt, cu, u, i, j, k, node);
  }
}
