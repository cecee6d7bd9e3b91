/* Smoothing kernels (docs/numerics.md section 4): the same arithmetic, in the
 * same order, as host/backend_ref.c. Indices are 32-bit: buffers are
 * limited to 2^32 values (checked on the host). Three programs are built
 * from this file (host/cl_program.c), each only when a solve needs it:
 * smooth, the level kernels (sweeps, residuals, multigrid level by level:
 * GPUs, the SOR fallback); smooth_blk (CGRID_BLK), the blocked multigrid
 * cycle (CPU devices); smooth_f32 (CGRID_BLK_F32 as well), that cycle in
 * float. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* The value type of the blocked multigrid cycle and of the helpers it
 * shares with the level kernels: double, or float in the program built
 * with CGRID_BLK_F32 (smooth_f32: the corrections of mixed-precision
 * cycles, eight rhs a vector). Weights, diagonals and transfer weights are
 * read as doubles and rounded where they are used. */
#ifdef CGRID_BLK_F32
typedef float mg_real;
typedef float8 mg_realv;
#define MG_RV 8
#define mg_vload vload8
#define mg_vstore vstore8
#else
typedef double mg_real;
typedef double4 mg_realv;
#define MG_RV 4
#define mg_vload vload4
#define mg_vstore vstore4
#endif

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
                                                   __global const double *w, uint *nb,
                                                   mg_real *wn) {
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
  for (int d = 0; d < 2 * dim; d++) wn[d] = (mg_real)w[node * 2 * dim + d];
}

/* v = stencil sum of u (+ source), relaxed by omega when relax != 0, for
 * every rhs of one node; u and v may be the same buffer (in-place red-black:
 * the stencil then reads only nodes of the other color). */
__attribute__((always_inline)) inline void relax_node(__global const mg_real *u,
                                                      __global mg_real *v, uint node, uint sn,
                                                      uint sr, int nrhs, int node_major,
                                                      const uint *nb, const mg_real *wn, int nd,
                                                      __global const mg_real *src, int has_src,
                                                      int relax, double omega) {
  int q = 0;
  mg_real om = (mg_real)omega;
  if (node_major) /* MG_RV rhs at a time: vector loads of contiguous values */
    for (; q + MG_RV <= nrhs; q += MG_RV) {
      mg_realv acc = (mg_realv)(0.0);
      for (int d = 0; d < nd; d++) acc += wn[d] * mg_vload(0, u + nb[d] + q);
      if (has_src) acc += mg_vload(0, src + node * sn + q);
      if (relax) {
        mg_realv old = mg_vload(0, u + node * sn + q);
        acc = old + om * (acc - old);
      }
      mg_vstore(acc, 0, v + node * sn + q);
    }
  for (; q < nrhs; q++) {
    uint off = q * sr;
    mg_real acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    if (relax) {
      mg_real old = u[node * sn + off];
      acc = old + om * (acc - old);
    }
    v[node * sn + off] = acc;
  }
}

#ifndef CGRID_BLK /* the level kernels: program smooth only */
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

#endif

/* Multigrid (host/smooth_mg.c; the reference is host/backend_ref.c). */
/* res = diag * (stencil sum + source - u) at unknown nodes, 0 elsewhere. */
__attribute__((always_inline)) inline void mg_residual_node(
    const int dim, const int n0, const int n1, const int n2, const int ends, const int nrhs,
    const int node_major, __global const uchar *mask, __global const double *w,
    __global const mg_real *u, __global const mg_real *src, const int has_src,
    __global const double *diag, __global mg_real *res, int i, int j, int k, uint node) {
  uint nn = (uint)n0 * n1 * n2, sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : nn;
  if (mask[node]) {
    for (int q = 0; q < nrhs; q++) res[node * sn + q * sr] = 0.0;
    return;
  }
  int nd = 2 * dim;
  uint nb[6];
  mg_real wn[6];
  stencil(dim, i, j, k, n0, n1, n2, ends, node, sn, w, nb, wn);
  mg_real dg = (mg_real)diag[node];
  int q = 0;
  if (node_major)
    for (; q + MG_RV <= nrhs; q += MG_RV) {
      mg_realv acc = (mg_realv)(0.0);
      for (int d = 0; d < nd; d++) acc += wn[d] * mg_vload(0, u + nb[d] + q);
      if (has_src) acc += mg_vload(0, src + node * sn + q);
      mg_vstore(dg * (acc - mg_vload(0, u + node * sn + q)), 0, res + node * sn + q);
    }
  for (; q < nrhs; q++) {
    uint off = q * sr;
    mg_real acc = 0.0;
    for (int d = 0; d < nd; d++) acc += wn[d] * u[nb[d] + off];
    if (has_src) acc += src[node * sn + off];
    res[node * sn + off] = dg * (acc - u[node * sn + off]);
  }
}

#ifndef CGRID_BLK /* the level kernels: program smooth only */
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

#endif

/* Coarse node: source = weighted mean of the fine residuals / diag, state 0. */
__attribute__((always_inline)) inline void mg_restrict_node(
    const int f0, const int f1, const int f2, const int c0, const int c1, const int c2,
    const int nrhs, const int node_major, __global const uchar *cmask, __global const double *cdiag,
    __global const int *ri, __global const double *rw, __global const mg_real *res,
    __global mg_real *csrc, __global mg_real *cu, int I, int J, int K, uint cn) {
  uint cnn = (uint)c0 * c1 * c2, fnn = (uint)f0 * f1 * f2;
  uint csn = node_major ? (uint)nrhs : 1u, csr = node_major ? 1u : cnn;
  uint sn = node_major ? (uint)nrhs : 1u, sr = node_major ? 1u : fnn;
  int oi = 3 * I, oj = 3 * (c0 + J), ok = 3 * (c0 + c1 + K);
  uint fn[27];
  mg_real wt[27]; /* rounded from the double products */
  int m = 0;
  if (!cmask[cn])
    for (int kk = 0; kk < 3; kk++) {
      int k = ri[ok + kk];
      if (k < 0) continue; /* an absent entry of one axis: its whole plane (2-D: two of three) */
      for (int jj = 0; jj < 3; jj++) {
        int j = ri[oj + jj];
        if (j < 0) continue;
        for (int ii = 0; ii < 3; ii++) {
          int i = ri[oi + ii];
          if (i < 0) continue;
          wt[m] = rw[oi + ii] * rw[oj + jj] * rw[ok + kk];
          fn[m++] = ((uint)i + (uint)f0 * ((uint)j + (uint)f1 * (uint)k)) * sn;
        }
      }
    }
  mg_real inv = (mg_real)(1.0 / cdiag[cn]);
  int q = 0;
  if (node_major)
    for (; q + MG_RV <= nrhs; q += MG_RV) {
      mg_realv acc = (mg_realv)(0.0);
      for (int e = 0; e < m; e++) acc += wt[e] * mg_vload(0, res + fn[e] + q);
      mg_vstore(acc * inv, 0, csrc + cn * csn + q);
      mg_vstore((mg_realv)(0.0), 0, cu + cn * csn + q);
    }
  for (; q < nrhs; q++) {
    mg_real acc = 0.0;
    for (int e = 0; e < m; e++) acc += wt[e] * res[fn[e] + q * sr];
    csrc[cn * csn + q * csr] = acc * inv;
    cu[cn * csn + q * csr] = 0.0;
  }
}

#ifndef CGRID_BLK /* the level kernels: program smooth only */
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

#endif

#ifdef CGRID_BLK /* the blocked cycle: programs smooth_blk and smooth_f32 */
/* ---- Blocked multigrid (host/smooth_mg.c; the reference is ref_blk_* in
 * host/backend_ref.c): a work-item per block of bw rhs (a multiple of 4, at
 * most 16; in smooth_f32 a multiple of 8, at most 32) runs whole V-cycles
 * on its block, so that a block's levels stay in its core's cache. Level l's table lv[l*MGL_N + ...]: node counts, ends, offsets of
 * its mask, weights and diagonal in the coarse-level arrays (level 0 has
 * its own buffers), of its transfers to level l+1 in xi (ints) and xd
 * (doubles), and of its state, source and residual in a block. */
enum {
  L_N0, L_N1, L_N2, L_ENDS, L_MASK, L_W, L_DIAG, L_PI, L_PT, L_RI, L_RW, L_X, L_S, L_R, L_INPL, MGL_N
};

typedef struct {
  int n0, n1, n2, ends, bw, inpl; /* inpl: no periodic axis of odd length */
  __global const uchar *mask;
  __global const double *w, *diag;
  __global mg_real *u, *src, *res;
} mg_level;

__attribute__((always_inline)) inline mg_level blk_level(int l, __global const int *lv, __global const uchar *mask0,
                          __global const uchar *maskc, __global const double *w0,
                          __global const double *wc, __global const double *diag0,
                          __global const double *diagc, __global mg_real *b, int bw) {
  __global const int *t = lv + l * MGL_N;
  mg_level v;
  v.n0 = t[L_N0];
  v.n1 = t[L_N1];
  v.n2 = t[L_N2];
  v.ends = t[L_ENDS];
  v.bw = bw;
  v.inpl = t[L_INPL];
  v.mask = l ? maskc + t[L_MASK] : mask0;
  v.w = l ? wc + t[L_W] : w0;
  v.diag = l ? diagc + t[L_DIAG] : diag0;
  v.u = b + (size_t)t[L_X] * bw; /* offsets in nodes of bw values */
  v.src = b + (size_t)t[L_S] * bw;
  v.res = b + (size_t)t[L_R] * bw;
  return v;
}

/* An interior node's stencil: its weights, read once for all its rhs (the
 * compiler cannot keep them across the state's stores), and the offsets of
 * its neighbours in values. */
typedef struct {
  mg_real w0, w1, w2, w3, w4, w5;
  size_t o1, o2, o3;
} blk_stencil;

__attribute__((always_inline)) inline blk_stencil blk_stencil_at(int dim, __global const double *w,
                                                                 uint node, uint s1, uint s2,
                                                                 int bw) {
  blk_stencil c;
  __global const double *wp = w + node * 2 * dim;
  c.w0 = (mg_real)wp[0];
  c.w1 = (mg_real)wp[1];
  c.w2 = (mg_real)wp[2];
  c.w3 = (mg_real)wp[3];
  c.w4 = dim == 3 ? (mg_real)wp[4] : 0.0f;
  c.w5 = dim == 3 ? (mg_real)wp[5] : 0.0f;
  c.o1 = bw;
  c.o2 = (size_t)s1 * bw;
  c.o3 = (size_t)s2 * bw;
  return c;
}

/* The stencil sum (+ source) of interior node `node` for four rhs from
 * h, in relax_node's order (i-1, i+1, j-1, j+1, k-1, k+1): plain offsets,
 * no tables. */
__attribute__((always_inline)) inline mg_realv blk_sum(int dim, __global const mg_real *u,
                                                      __global const mg_real *src, int has_src,
                                                      blk_stencil c, uint node, int bw, int h) {
  __global const mg_real *p = u + node * bw + h;
  mg_realv acc = (mg_realv)(0.0);
  acc += c.w0 * mg_vload(0, p - c.o1);
  acc += c.w1 * mg_vload(0, p + c.o1);
  acc += c.w2 * mg_vload(0, p - c.o2);
  acc += c.w3 * mg_vload(0, p + c.o2);
  if (dim == 3) {
    acc += c.w4 * mg_vload(0, p - c.o3);
    acc += c.w5 * mg_vload(0, p + c.o3);
  }
  if (has_src) acc += mg_vload(0, src + node * bw + h);
  return acc;
}

/* Whether row (j, k) is away from the ends of axes 1 and 2. */
inline int blk_inner_row(int dim, mg_level v, int j, int k) {
  return j > 0 && j < v.n1 - 1 && (dim == 2 || (k > 0 && k < v.n2 - 1));
}

/* A red-black half-sweep from u into v (every node written), as the
 * two-buffer jacobi kernel does it: for levels where a periodic axis of
 * odd length joins nodes of one color. */
void blk_pass(int dim, mg_level l, __global const mg_real *u, __global mg_real *v, int has_src,
              int color, double omega) {
  for (int k = 0; k < l.n2; k++)
    for (int j = 0; j < l.n1; j++)
      for (int i = 0; i < l.n0; i++) {
        uint node = (uint)i + (uint)l.n0 * ((uint)j + (uint)l.n1 * k);
        if (l.mask[node] || ((i + j + k) & 1) != color) {
          for (int h = 0; h < l.bw; h += MG_RV)
            mg_vstore(mg_vload(0, u + node * l.bw + h), 0, v + node * l.bw + h);
          continue;
        }
        uint nb[6];
        mg_real wn[6];
        stencil(dim, i, j, k, l.n0, l.n1, l.n2, l.ends, node, l.bw, l.w, nb, wn);
        relax_node(u, v, node, l.bw, 1, l.bw, 1, nb, wn, 2 * dim, l.src, has_src, 1, omega);
      }
}

/* A part of a level: rows j in [jb, je) of planes k in [kb, ke). */
typedef struct {
  int kb, ke, jb, je;
} blk_span;

inline blk_span blk_all(mg_level v) {
  blk_span p = {0, v.n2, 0, v.n1};
  return p;
}

/* Row r of the last axis: a row j in 2-D, a plane k in 3-D. */
inline blk_span blk_row(int dim, mg_level v, int r) {
  blk_span p = {dim == 3 ? r : 0, dim == 3 ? r + 1 : 1, dim == 3 ? 0 : r, dim == 3 ? v.n1 : r + 1};
  return p;
}

/* What precedes and follows a level's sweeps in the wavefront: the
 * prolongation, or (the float correction's level 0) the state set to 0
 * ahead of the first half-sweep; the residual or the norms. */
enum { HEAD_NONE, HEAD_PROLONG, HEAD_ZERO };
enum { TAIL_NONE, TAIL_RESIDUAL, TAIL_NORMS };

/* The state of a span set to 0. */
void blk_zero(mg_level v, blk_span p) {
  for (int k = p.kb; k < p.ke; k++)
    for (int j = p.jb; j < p.je; j++)
      for (uint node = (uint)v.n0 * ((uint)j + (uint)v.n1 * k), e = node + v.n0; node < e; node++)
        for (int h = 0; h < v.bw; h += MG_RV) mg_vstore((mg_realv)(0.0), 0, v.u + node * v.bw + h);
}

/* In-place red-black half-sweep of one color over a span. res_out (the
 * last half-sweep before the residual or the norms, wavefront only): each
 * interior unknown node also leaves its residual in res, scaled by its
 * diagonal (TAIL_RESIDUAL) or not (TAIL_NORMS): its neighbours are of the
 * other color and no longer change, so this is the value the residual
 * stage would compute, bit for bit, and that stage skips these nodes. */
__attribute__((always_inline)) inline void blk_half(int dim, mg_level v, int has_src, int color,
                                                    double omega, int res_out, blk_span p) {
  uint s1 = (uint)v.n0, s2 = (uint)v.n0 * v.n1;
  mg_real om = (mg_real)omega;
  for (int k = p.kb; k < p.ke; k++)
    for (int j = p.jb; j < p.je; j++) {
      int inner = blk_inner_row(dim, v, j, k);
      for (int i = (color + j + k) & 1; i < v.n0; i += 2) {
        uint node = (uint)i + s1 * ((uint)j + (uint)v.n1 * k);
        if (v.mask[node]) continue;
        if (inner && i > 0 && i < v.n0 - 1) {
          blk_stencil c = blk_stencil_at(dim, v.w, node, s1, s2, v.bw);
          mg_real dg = res_out == TAIL_RESIDUAL ? (mg_real)v.diag[node] : 1.0f;
          for (int h = 0; h < v.bw; h += MG_RV) {
            mg_realv acc = blk_sum(dim, v.u, v.src, has_src, c, node, v.bw, h);
            mg_realv old = mg_vload(0, v.u + node * v.bw + h), nw = old + om * (acc - old);
            mg_vstore(nw, 0, v.u + node * v.bw + h);
            if (res_out == TAIL_RESIDUAL) mg_vstore(dg * (acc - nw), 0, v.res + node * v.bw + h);
            if (res_out == TAIL_NORMS) mg_vstore(acc - nw, 0, v.res + node * v.bw + h);
          }
          continue;
        }
        uint nb[6];
        mg_real wn[6];
        stencil(dim, i, j, k, v.n0, v.n1, v.n2, v.ends, node, v.bw, v.w, nb, wn);
        relax_node(v.u, v.u, node, v.bw, 1, v.bw, 1, nb, wn, 2 * dim, v.src, has_src, 1, omega);
      }
    }
}

/* Red-black sweeps over the whole level: in place, or through the residual
 * array and back. */
void blk_sweeps(int dim, mg_level v, int has_src, int iters, double omega) {
  for (int it = 0; it < iters; it++)
    for (int color = 0; color < 2; color++) {
      if (v.inpl)
        blk_half(dim, v, has_src, color, omega, 0, blk_all(v));
      else
        blk_pass(dim, v, color ? v.res : v.u, color ? v.u : v.res, has_src, color, omega);
    }
}

/* res = diag (stencil sum + source - u) at unknown nodes, 0 elsewhere. */
void blk_residual(int dim, mg_level v, int has_src, int done, blk_span p) {
  uint s1 = (uint)v.n0, s2 = (uint)v.n0 * v.n1;
  for (int k = p.kb; k < p.ke; k++)
    for (int j = p.jb; j < p.je; j++) {
      int inner = blk_inner_row(dim, v, j, k);
      for (int i = 0; i < v.n0; i++) {
        uint node = (uint)i + s1 * ((uint)j + (uint)v.n1 * k);
        if (inner && i > 0 && i < v.n0 - 1 && !v.mask[node]) {
          if (((i + j + k) & 1) == done) continue; /* left by the last half-sweep */
          mg_real dg = (mg_real)v.diag[node];
          blk_stencil c = blk_stencil_at(dim, v.w, node, s1, s2, v.bw);
          for (int h = 0; h < v.bw; h += MG_RV) {
            mg_realv acc = blk_sum(dim, v.u, v.src, has_src, c, node, v.bw, h);
            mg_vstore(dg * (acc - mg_vload(0, v.u + node * v.bw + h)), 0, v.res + node * v.bw + h);
          }
          continue;
        }
        mg_residual_node(dim, v.n0, v.n1, v.n2, v.ends, v.bw, 1, v.mask, v.w, v.u, v.src, has_src,
                         v.diag, v.res, i, j, k, node);
      }
    }
}

#ifndef CGRID_BLK_F32
/* Where sf (the mixed-precision cycles' float source) is given, an
 * unknown's residual r also becomes the correction's source (0 at Dirichlet
 * nodes): the next float cycle, which starts from 0, solves for u's error. */
inline void blk_defect_out(__global float *sf, uint at, double4 r) {
  if (sf) vstore4(convert_float4(r), 0, sf + at);
}

inline void blk_defect_zero(__global float *sf, uint node, int bw) {
  for (int h = 0; sf && h < bw; h += 4) blk_defect_out(sf, node * bw + h, (double4)(0.0));
}

/* Adds the squared residuals of a span to a[] and (want0) the squared
 * zero-start residuals to a0[], four rhs per entry, nodes in order. zs: the
 * unknowns are zero and there is no source, so an interior node without a
 * Dirichlet neighbour adds exact zeros to both and is skipped. */
__attribute__((always_inline)) inline void blk_norms(int dim, mg_level v, int has_src, double4 *a,
                                                     double4 *a0, int want0, int zs, int done,
                                                     blk_span p, __global float *sf) {
  int nd = 2 * dim;
  uint s1 = (uint)v.n0, s2 = (uint)v.n0 * v.n1;
  for (int k = p.kb; k < p.ke; k++)
    for (int j = p.jb; j < p.je; j++) {
      int inner = blk_inner_row(dim, v, j, k);
      for (int i = 0; i < v.n0; i++) {
        uint node = (uint)i + s1 * ((uint)j + (uint)v.n1 * k);
        if (v.mask[node]) {
          blk_defect_zero(sf, node, v.bw);
          continue;
        }
        if (inner && i > 0 && i < v.n0 - 1) {
          uint nb[6] = {node - 1, node + 1, node - s1, node + s1, node - s2, node + s2};
          if (zs) {
            int any = 0;
            for (int d = 0; d < nd; d++) any |= v.mask[nb[d]];
            if (!any) {
              blk_defect_zero(sf, node, v.bw);
              continue;
            }
          }
          if (((i + j + k) & 1) == done) { /* left by the last half-sweep */
            for (int h = 0; h < v.bw; h += 4) {
              double4 r = vload4(0, v.res + node * v.bw + h);
              a[h / 4] += r * r;
            }
            continue;
          }
          blk_stencil c = blk_stencil_at(dim, v.w, node, s1, s2, v.bw);
          for (int h = 0; h < v.bw; h += 4) {
            double4 r = blk_sum(dim, v.u, v.src, has_src, c, node, v.bw, h) -
                        vload4(0, v.u + node * v.bw + h);
            a[h / 4] += r * r;
            blk_defect_out(sf, node * v.bw + h, r);
            if (!want0) continue;
            double4 acc0 = (double4)(0.0); /* the generic path's sum below, term by term */
            for (int d = 0; d < nd; d++)
              if (v.mask[nb[d]]) acc0 += v.w[node * nd + d] * vload4(0, v.u + nb[d] * v.bw + h);
            if (has_src) acc0 += vload4(0, v.src + node * v.bw + h);
            a0[h / 4] += acc0 * acc0;
          }
          continue;
        }
        for (int h = 0; h < v.bw; h += 4) {
          double4 acc = (double4)(0.0), acc0 = (double4)(0.0);
          for (int d = 0; d < nd; d++) {
            uint nb = (uint)neighbor(d, i, j, k, v.n0, v.n1, v.n2, v.ends);
            double wd = v.w[node * nd + d];
            double4 un = vload4(0, v.u + nb * v.bw + h);
            acc += wd * un;
            if (v.mask[nb]) acc0 += wd * un;
          }
          if (has_src) {
            double4 f = vload4(0, v.src + node * v.bw + h);
            acc += f;
            acc0 += f;
          }
          double4 r = acc - vload4(0, v.u + node * v.bw + h);
          a[h / 4] += r * r;
          blk_defect_out(sf, node * v.bw + h, r);
          if (want0) a0[h / 4] += acc0 * acc0;
        }
      }
    }
}

#endif

/* Fine unknowns of a span += the interpolated coarse state:
 * mg_prolong_node's arithmetic (weights (w_i w_j) w_k, nonzero corners in
 * bit order) with the 1-D rules looked up once per axis index. */
void blk_prolong(int dim, mg_level f, mg_level c, __global const int *pi,
                 __global const double *pt, blk_span p) {
  int o1 = f.n0, o2 = f.n0 + f.n1;
  for (int k = p.kb; k < p.ke; k++) {
    int K[2] = {pi[2 * (o2 + k)], pi[2 * (o2 + k) + 1]};
    double wk[2] = {1.0 - pt[o2 + k], pt[o2 + k]};
    for (int j = p.jb; j < p.je; j++) {
      int J[2] = {pi[2 * (o1 + j)], pi[2 * (o1 + j) + 1]};
      double wj[2] = {1.0 - pt[o1 + j], pt[o1 + j]};
      for (int i = 0; i < f.n0; i++) {
        uint node = (uint)i + (uint)f.n0 * ((uint)j + (uint)f.n1 * k);
        if (f.mask[node]) continue;
        int I[2] = {pi[2 * i], pi[2 * i + 1]};
        double wi[2] = {1.0 - pt[i], pt[i]};
        uint cn[8];    /* the corners that carry weight, in bit order */
        mg_real wt[8]; /* rounded from the double products */
        int m = 0;
        for (int b = 0; b < (1 << dim); b++) { /* 2-D: wk = {1, 0}, the upper four weigh 0 */
          double w = 1.0 * wi[b & 1] * wj[(b >> 1) & 1] * wk[b >> 2];
          if (w == 0.0) continue;
          wt[m] = w;
          cn[m++] =
              ((uint)I[b & 1] + (uint)c.n0 * ((uint)J[(b >> 1) & 1] + (uint)c.n1 * K[b >> 2])) *
              c.bw;
        }
        for (int h = 0; h < f.bw; h += MG_RV) { /* an accumulator in registers, rhs by rhs */
          mg_realv acc = (mg_realv)(0.0);
          for (int e = 0; e < m; e++) acc += wt[e] * mg_vload(0, c.u + cn[e] + h);
          mg_vstore(mg_vload(0, f.u + node * f.bw + h) + acc, 0, f.u + node * f.bw + h);
        }
      }
    }
  }
}

/* The restriction of f's residual into coarse rows [R0, R1) of c's last
 * axis (planes in 3-D): mg_restrict_node's sums, coarse nodes in order. */
void blk_restrict(int dim, mg_level f, mg_level c, __global const int *ri,
                  __global const double *rw, int R0, int R1) {
  for (int R = R0; R < R1; R++)
    for (int K = dim == 3 ? R : 0; K < (dim == 3 ? R + 1 : c.n2); K++)
      for (int J = dim == 3 ? 0 : R; J < (dim == 3 ? c.n1 : R + 1); J++)
        for (int I = 0; I < c.n0; I++)
          mg_restrict_node(f.n0, f.n1, f.n2, c.n0, c.n1, c.n2, f.bw, 1, c.mask, c.diag, ri, rw,
                           f.res, c.src, c.u, I, J, K,
                           (uint)I + (uint)c.n0 * ((uint)J + (uint)c.n1 * K));
}

/* The last fine row of the last axis that coarse row R's restriction reads. */
inline int blk_last_fine(int dim, mg_level c, __global const int *ri, int R) {
  __global const int *e = ri + 3 * (c.n0 + (dim == 3 ? c.n1 : 0) + R);
  return max(e[0], max(e[1], e[2]));
}

/* Whether a level's stages can run as one pass over its rows (blk_wave):
 * in-place sweeps, and the last axis not periodic (its rows' neighbours
 * are then rows r - 1 and r + 1 only). */
inline int blk_waves(int dim, mg_level v) {
  return v.inpl && end_kind(v.ends, 2 * (dim - 1)) != 2;
}

/* The stages of one side of a cycle on one level, as a wavefront over the
 * rows of the last axis: the prolongation from c (prolong != 0), `iters`
 * red-black sweeps, then the residual (restricted into c row by row as
 * soon as a coarse row's fine rows are done) or the norms. pi/pt: the
 * prolongation's tables, or the restriction's with TAIL_RESIDUAL. Stage s
 * of row r runs at step r + s, the stages of a step in order. A stage of row r reads rows
 * r - 1 to r + 1, which the stage before has finished there (its row r + 1
 * ran earlier in the same step) and the stage after has not yet touched, so
 * every value is the one stage-by-stage passes over the whole level give,
 * bit for bit, while each row goes through the cache once instead of once
 * per stage. */
void blk_wave(int dim, mg_level f, int has_src, int iters, double omega, int head, mg_level c,
              __global const int *pi, __global const double *pt, int tail, double4 *a) {
  int nrow = dim == 3 ? f.n2 : f.n1, np = head != HEAD_NONE, R = 0;
  int ns = np + 2 * iters + (tail != TAIL_NONE);
  int done = iters ? 1 : -1; /* the color of the last half-sweep, whose nodes left their residual */
  for (int t = 0; t < nrow + ns - 1; t++)
    for (int s = 0; s < ns; s++) {
      int r = t - s, h = s - np;
      if (r < 0 || r >= nrow) continue;
      blk_span p = blk_row(dim, f, r);
      if (h < 0 && head == HEAD_PROLONG)
        blk_prolong(dim, f, c, pi, pt, p);
      else if (h < 0)
        blk_zero(f, p);
      else if (h < 2 * iters) {
        if (h < 2 * iters - 1 || tail == TAIL_NONE) /* constant res_out: one loop each */
          blk_half(dim, f, has_src, h & 1, omega, TAIL_NONE, p);
        else if (tail == TAIL_RESIDUAL)
          blk_half(dim, f, has_src, 1, omega, TAIL_RESIDUAL, p);
        else
          blk_half(dim, f, has_src, 1, omega, TAIL_NORMS, p);
      } else if (tail == TAIL_RESIDUAL) {
        blk_residual(dim, f, has_src, done, p);
        int R1 = R; /* coarse rows whose fine rows are all done: restricted while in cache */
        while (R1 < (dim == 3 ? c.n2 : c.n1) && blk_last_fine(dim, c, pi, R1) <= r) R1++;
        blk_restrict(dim, f, c, pi, pt, R, R1);
        R = R1;
      } else {
#ifndef CGRID_BLK_F32
        blk_norms(dim, f, has_src, a, a, 0, 0, done, p, 0); /* a0 unused without want0 */
#endif
      }
    }
}

__kernel void mg_blk(const int dim, const int nlev, __global const int *lv,
                     __global const uchar *mask0, __global const uchar *maskc,
                     __global const double *w0, __global const double *wc,
                     __global const double *diag0, __global const double *diagc,
                     __global const int *xi, __global const double *xd, __global mg_real *state,
                     const ulong bstride, const int has_src0, const int pre, const int post,
                     const int csweeps, const double comega, const double omega,
                     const int cycle,
                     __global const int *active, __global double *rn, __global double *rn0,
                     const int nblk, const int bw, const int wave, const int zs) {
  int blk = get_global_id(0);
  if (blk >= nblk || (cycle && !active[blk])) return;
  __global mg_real *b = state + (size_t)blk * bstride;
#ifdef CGRID_BLK_F32
  const int tail0 = TAIL_NONE; /* the norms come with the double defect pass */
  const int head0 = HEAD_ZERO; /* the correction starts at 0 */
#else
  const int tail0 = TAIL_NORMS;
  const int head0 = HEAD_NONE;
#endif
  double4 a[4], a0[4];
  for (int h = 0; h < 4; h++) a[h] = a0[h] = (double4)(0.0);
  int normed = 0; /* the norms came with the last stage */
#define LEVEL(l) blk_level((l), lv, mask0, maskc, w0, wc, diag0, diagc, b, bw)
  if (cycle) {
    for (int l = 0; l < nlev - 1; l++) {
      mg_level f = LEVEL(l), c = LEVEL(l + 1);
      int hs = l > 0 || has_src0;
      __global const int *ri = xi + lv[l * MGL_N + L_RI];
      __global const double *rw = xd + lv[l * MGL_N + L_RW];
      int head = l ? HEAD_NONE : head0;
      if (wave && blk_waves(dim, f)) { /* the restriction comes with the residual's rows */
        blk_wave(dim, f, hs, pre, omega, head, c, ri, rw, TAIL_RESIDUAL, a);
      } else {
        if (head == HEAD_ZERO) blk_zero(f, blk_all(f));
        blk_sweeps(dim, f, hs, pre, omega);
        blk_residual(dim, f, hs, -1, blk_all(f));
        blk_restrict(dim, f, c, ri, rw, 0, dim == 3 ? c.n2 : c.n1);
      }
    }
    blk_sweeps(dim, LEVEL(nlev - 1), nlev > 1 || has_src0, csweeps, comega);
    for (int l = nlev - 2; l >= 0; l--) {
      mg_level f = LEVEL(l), c = LEVEL(l + 1);
      __global const int *pi = xi + lv[l * MGL_N + L_PI];
      __global const double *pt = xd + lv[l * MGL_N + L_PT];
      int hs = l > 0 || has_src0;
      if (wave && blk_waves(dim, f)) {
        blk_wave(dim, f, hs, post, omega, HEAD_PROLONG, c, pi, pt, l ? TAIL_NONE : tail0, a);
        normed = (l == 0) & (tail0 == TAIL_NORMS);
      } else {
        blk_prolong(dim, f, c, pi, pt, blk_all(f));
        blk_sweeps(dim, f, hs, post, omega);
      }
    }
  }
#ifndef CGRID_BLK_F32
  if (!normed)
    blk_norms(dim, LEVEL(0), has_src0, a, a0, !cycle, zs && !cycle && !has_src0, -1,
              blk_all(LEVEL(0)), 0);
  for (int h = 0; h < bw; h += 4) {
    vstore4(a[h / 4], 0, rn + blk * bw + h);
    if (!cycle) vstore4(a0[h / 4], 0, rn0 + blk * bw + h);
  }
#endif
#undef LEVEL
}

#ifndef CGRID_BLK_F32
/* u += e (the float correction) at the unknowns of a span. */
void blk_update(mg_level v, __global const float *ef, blk_span p) {
  for (int k = p.kb; k < p.ke; k++)
    for (int j = p.jb; j < p.je; j++)
      for (int i = 0; i < v.n0; i++) {
        uint node = (uint)i + (uint)v.n0 * ((uint)j + (uint)v.n1 * k);
        if (v.mask[node]) continue;
        for (int h = 0; h < v.bw; h += 4) {
          __global double *u = v.u + node * v.bw + h;
          vstore4(vload4(0, u) + convert_double4(vload4(0, ef + node * v.bw + h)), 0, u);
        }
      }
}

/* Mixed-precision cycles (the float V-cycle in smooth_f32 between two of
 * these): level 0's u += the float correction e (update != 0), then the
 * norms of the double residual, which becomes the next correction's source
 * (the float cycle sets e back to 0 itself). The update of row r runs
 * before the residual of row r - 1, which reads rows r - 2 to r: one pass
 * over level 0 unless its last axis is periodic. */
__kernel void mg_blk_defect(const int dim, __global const int *lv, __global const uchar *mask0,
                            __global const double *w0, __global const double *diag0,
                            __global double *state, const ulong bstride, __global float *fstate,
                            const int has_src0, const int update, const int zs,
                            __global const int *active, __global double *rn,
                            __global double *rn0, const int nblk, const int bw) {
  int blk = get_global_id(0);
  if (blk >= nblk || (update && !active[blk])) return;
  mg_level v = blk_level(0, lv, mask0, mask0, w0, w0, diag0, diag0,
                         state + (size_t)blk * bstride, bw);
  __global float *fb = fstate + (size_t)blk * bstride;
  __global float *ef = fb + (size_t)lv[L_X] * bw, *sf = fb + (size_t)lv[L_S] * bw;
  double4 a[8], a0[8];
  for (int h = 0; h < 8; h++) a[h] = a0[h] = (double4)(0.0);
  int nrow = dim == 3 ? v.n2 : v.n1, wave = end_kind(v.ends, 2 * (dim - 1)) != 2;
  int z = zs && !has_src0;
  int nstep = wave ? nrow + 1 : 2; /* the rows as a wavefront, or the whole level twice */
  for (int t = 0; t < nstep; t++) {
    if (update && t < nstep - 1) blk_update(v, ef, wave ? blk_row(dim, v, t) : blk_all(v));
    if (t == 0) continue;
    blk_span p = wave ? blk_row(dim, v, t - 1) : blk_all(v);
    if (update) /* constant flags: the cycles' norms without the zero-start sums */
      blk_norms(dim, v, has_src0, a, a0, 0, 0, -1, p, sf);
    else
      blk_norms(dim, v, has_src0, a, a0, 1, z, -1, p, sf);
  }
  for (int h = 0; h < bw; h += 4) {
    vstore4(a[h / 4], 0, rn + blk * bw + h);
    if (!update) vstore4(a0[h / 4], 0, rn0 + blk * bw + h);
  }
}
#endif

#ifndef CGRID_BLK_F32
/* Between the loaded state (and source), or columns cols[] of a
 * node-major array of ustride values a node (has_cols: zero at unknown
 * nodes, so only the Dirichlet rows are read), and level 0 of the blocks:
 * work-item per node. */
__kernel void mg_blk_pack(const uint nn, const int nrhs, const int node_major,
                          __global double *u, const uint ustride, __global const int *cols,
                          const int has_cols, __global const uchar *mask,
                          __global const double *src, const int has_src,
                          __global double *state, const ulong bstride, const uint x0,
                          const uint s0, const int nblk, const int bw, const int unpack) {
  uint node = get_global_id(0);
  if (node >= nn) return;
  uint sn = node_major ? ustride : 1u, sr = node_major ? 1u : nn;
  if (has_cols && !unpack && !has_src && !mask[node]) { /* an unknown: zero in every block */
    for (int k = 0; k < nblk; k++)
      for (int j = 0; j < bw; j += 4)
        vstore4((double4)(0.0), 0, state + (size_t)k * bstride + x0 + node * bw + j);
    return;
  }
  for (int k = 0; k < nblk; k++) {
    __global double *b = state + (size_t)k * bstride;
    for (int j = 0; j < bw; j++) {
      int q = k * bw + j;
      size_t at = (size_t)node * sn + (q < nrhs ? (uint)(has_cols ? cols[q] : q) * sr : 0);
      if (unpack) {
        if (q < nrhs) u[at] = b[x0 + node * bw + j];
        continue;
      }
      b[x0 + node * bw + j] = q < nrhs && (!has_cols || mask[node]) ? u[at] : 0.0;
      if (has_src) b[s0 + node * bw + j] = q < nrhs ? src[at] : 0.0;
    }
  }
}
#endif
#endif /* CGRID_BLK */
