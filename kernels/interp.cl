/* Perturbation field, interpolation to points and the transposes
 * (docs/numerics.md section 6). Same arithmetic and summation order as the
 * reference path in host/backend_ref.c, so results agree to rounding and
 * every run gives the same bits. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

/* field[node*fs+c] = sum_p T[(node*ncol+p)*dim+c] * v[p], fs = FSTRIDE(dim)
 * (3-D nodes padded to four, the pad 0: one aligned load a corner in
 * interp3); TT is the table's storage type (double, or float for float32
 * tables). */
#define FSTRIDE(dim) ((dim) == 3 ? 4 : (dim))
#define FIELD_KERNELS(SUFFIX, TT)                                                                 \
  __kernel void field##SUFFIX(const uint nnodes, const int ncol, const int dim,                   \
                              __global const TT *T, __global const double *v,                     \
                              __global double *f) {                                               \
    uint node = get_global_id(0);                                                                 \
    if (node >= nnodes) return;                                                                   \
    __global const TT *t = T + (size_t)node * ncol * dim;                                         \
    for (int c = 0; c < dim; c++) {                                                               \
      double acc = 0.0;                                                                           \
      for (int p = 0; p < ncol; p++) acc += (double)t[p * dim + c] * v[p];                        \
      f[(size_t)node * FSTRIDE(dim) + c] = acc;                                                   \
    }                                                                                             \
    for (int c = dim; c < FSTRIDE(dim); c++) f[(size_t)node * FSTRIDE(dim) + c] = 0.0;           \
  }                                                                                               \
  /* part[blk*ncol+p] = sum over the nodes of block blk (ascending) and c of */                   \
  /* T[(node*ncol+p)*dim+c] g[node*dim+c]; field_t_sum adds the blocks up. */                     \
  __kernel void field_t##SUFFIX(const uint nnodes, const int ncol, const int dim, const int nblk, \
                                __global const TT *T, __global const double *g,                   \
                                __global double *part) {                                          \
    int p = get_global_id(0), blk = get_global_id(1);                                             \
    if (p >= ncol || blk >= nblk) return;                                                         \
    uint bs = (nnodes + nblk - 1) / nblk, lo = blk * bs, hi = min(nnodes, lo + bs);               \
    double acc = 0.0;                                                                             \
    for (uint node = lo; node < hi; node++)                                                       \
      for (int c = 0; c < dim; c++)                                                               \
        acc += (double)T[((size_t)node * ncol + p) * dim + c] * g[(size_t)node * dim + c];        \
    part[(size_t)blk * ncol + p] = acc;                                                           \
  }                                                                                            \
  /* The same partials, a work-item per node block reading table rows in  */ \
  /* order (for CPU devices: one contiguous stream); same sums, same bits. */ \
  __kernel void field_t_rows##SUFFIX(const uint nnodes, const int ncol, const int dim,         \
                                     const int nblk, __global const TT *T,                     \
                                     __global const double *g, __global double *part) {        \
    int blk = get_global_id(0);                                                                \
    if (blk >= nblk) return;                                                                   \
    uint bs = (nnodes + nblk - 1) / nblk, lo = blk * bs, hi = min(nnodes, lo + bs);             \
    __global double *acc = part + (size_t)blk * ncol;                                          \
    for (int p = 0; p < ncol; p++) acc[p] = 0.0;                                               \
    for (uint node = lo; node < hi; node++) {                                                  \
      __global const TT *t = T + (size_t)node * ncol * dim;                                    \
      __global const double *gn = g + (size_t)node * dim;                                      \
      for (int p = 0; p < ncol; p++) {                                                         \
        double a = acc[p];                                                                     \
        for (int c = 0; c < dim; c++) a += (double)t[p * dim + c] * gn[c];                     \
        acc[p] = a;                                                                            \
      }                                                                                        \
    }                                                                                          \
  }
FIELD_KERNELS(, double)
FIELD_KERNELS(_f32, float)

/* gcol[p] = sum of the block partials of field_t, blocks ascending. */
__kernel void field_t_sum(const int ncol, const int nblk, __global const double *part,
                          __global double *gcol) {
  int p = get_global_id(0);
  if (p >= ncol) return;
  double acc = 0.0;
  for (int b = 0; b < nblk; b++) acc += part[(size_t)b * ncol + p];
  gcol[p] = acc;
}

/* Every interpolation kernel takes a run of `run` slots per work-item (one
 * on GPUs, thousands with work-groups of one on CPU devices, where a
 * vectorized work-item loop would read the corners by slow gathers) and,
 * where the association sorted its points by cell (`sorted`), slot q holds
 * point order[q]: cell and xi are stored by slot, x_in and x_out by point,
 * so the output keeps the user's order; x_in too, unless in_slots (the
 * association's copy of the points by slot, read in order). */
#define FOR_SLOTS(q)                                                 \
  _Pragma("clang loop vectorize(disable) interleave(disable)")       \
  for (uint q = get_global_id(0) * run, end_ = min(npts, q + run); q < end_; q++)
/* p: the point of slot q (where x_out is written), pin: where x_in is read */
#define SLOT_POINTS(q, p, pin) const uint p = sorted ? order[q] : (q), pin = in_slots ? (q) : p
#define SLOT_ARGS const uint npts, const uint run, const int sorted, const int in_slots, \
                  __global const uint *order

/* A slot's base: x_in, or 0.0 where x_in is NULL (0.0 + acc: the bits of
 * a zero x_in, without reading one). */
#define BASE3(i) (x_in ? vload3((i), x_in) : (double3)(0.0))

/* x_out = x_in + sum_corners w_k field[corner_k]; x_out may alias x_in.
 * The cell's two node indices per axis (wrapped on periodic axes) and
 * weights are found once; corners in bit order, weights multiplied in axis
 * order, as in the reference path. */
__kernel void interp(SLOT_ARGS,
                     const int dim, const int n0, const int n1, const int n2, const int periodic,
                     __global const int *cell, __global const double *xi,
                     __global const double *f, __global const double *x_in,
                     __global double *x_out) {
  FOR_SLOTS(q) {
    SLOT_POINTS(q, p, pin);
    int c = cell[q];
    double acc[3] = {0.0, 0.0, 0.0};
    if (c >= 0) {
      int nc0 = (periodic & 1) ? n0 : n0 - 1, nc1 = (periodic & 2) ? n1 : n1 - 1;
      int ci = c % nc0, cj = (c / nc0) % nc1, ck = c / (nc0 * nc1);
      int iv[2] = {ci, ci + 1 == n0 ? 0 : ci + 1}, jv[2] = {cj, cj + 1 == n1 ? 0 : cj + 1};
      int kv[2] = {ck, dim == 3 ? (ck + 1 == n2 ? 0 : ck + 1) : 0};
      double w0[2] = {1.0 - xi[q * dim], xi[q * dim]},
             w1[2] = {1.0 - xi[q * dim + 1], xi[q * dim + 1]};
      double w2[2] = {dim == 3 ? 1.0 - xi[q * dim + 2] : 1.0, dim == 3 ? xi[q * dim + 2] : 0.0};
      for (int k = 0; k < (1 << dim); k++) {
        int a = k & 1, b = (k >> 1) & 1, e = (k >> 2) & 1;
        double w = w0[a] * w1[b];
        if (dim == 3) w *= w2[e];
        size_t node = (size_t)iv[a] + (size_t)n0 * ((size_t)jv[b] + (size_t)n1 * kv[e]);
        for (int d = 0; d < dim; d++) acc[d] += w * f[node * FSTRIDE(dim) + d];
      }
    }
    for (int d = 0; d < dim; d++) x_out[p * dim + d] = (x_in ? x_in[pin * dim + d] : 0.0) + acc[d];
  }
}

/* Trilinear sum of the 3-vectors of f (padded to four) at corners
 * i + j + k (i in {i0, i1}, j in {j0, j1}, k in {k0, k1} node offsets), in
 * interp's order: corners in bit order, weights multiplied by axis; the
 * pad lane is dropped. */
#define F4(n) (((__global const double4 *)f)[n]) /* aligned: buffers are */
__attribute__((always_inline)) inline double3 trilinear3(double3 t, __global const double *f,
                                                         uint i0, uint i1, uint j0, uint j1,
                                                         uint k0, uint k1) {
  double a0 = 1.0 - t.x, b0 = 1.0 - t.y, e0 = 1.0 - t.z;
  double4 acc = (double4)(0.0);
  acc += a0 * b0 * e0 * F4(i0 + j0 + k0);
  acc += t.x * b0 * e0 * F4(i1 + j0 + k0);
  acc += a0 * t.y * e0 * F4(i0 + j1 + k0);
  acc += t.x * t.y * e0 * F4(i1 + j1 + k0);
  acc += a0 * b0 * t.z * F4(i0 + j0 + k1);
  acc += t.x * b0 * t.z * F4(i1 + j0 + k1);
  acc += a0 * t.y * t.z * F4(i0 + j1 + k1);
  acc += t.x * t.y * t.z * F4(i1 + j1 + k1);
  return acc.xyz;
}

/* The 3-D case of interp, straight-line: the same corners, weights and
 * summation order, with 3-vectors (no loops of run-time length). */
__kernel void interp3(SLOT_ARGS,
                      const int n0, const int n1, const int n2, const int periodic,
                      __global const int *cell, __global const double *xi, __global const double *f,
                      __global const double *x_in, __global double *x_out) {
  FOR_SLOTS(q) {
    SLOT_POINTS(q, p, pin);
    int c = cell[q];
    double3 acc = (double3)(0.0);
    if (c >= 0) {
      int nc0 = (periodic & 1) ? n0 : n0 - 1, nc1 = (periodic & 2) ? n1 : n1 - 1;
      int r = c / nc0, ci = c - r * nc0, ck = r / nc1, cj = r - ck * nc1;
      uint i1 = ci + 1 == n0 ? 0 : ci + 1;
      uint j0 = (uint)n0 * cj, j1 = (uint)n0 * (cj + 1 == n1 ? 0 : cj + 1);
      uint k0 = (uint)n0 * n1 * ck, k1 = (uint)n0 * n1 * (ck + 1 == n2 ? 0 : ck + 1);
      acc = trilinear3(vload3(q, xi), f, ci, i1, j0, j1, k0, k1);
    }
    vstore3(BASE3(pin) + acc, p, x_out);
  }
}

/* interp3 on a grid without periodic axes, cell[q] holding the cell's
 * first corner node: the corners are at fixed offsets (no division). */
__kernel void interp3_base(SLOT_ARGS, const int n0, const int n1,
                           __global const int *cell, __global const double *xi,
                           __global const double *f, __global const double *x_in,
                           __global double *x_out) {
  FOR_SLOTS(q) {
    SLOT_POINTS(q, p, pin);
    int c = cell[q];
    double3 acc = (double3)(0.0);
    if (c >= 0) acc = trilinear3(vload3(q, xi), f, c, c + 1, 0, n0, 0, (uint)n0 * n1);
    vstore3(BASE3(pin) + acc, p, x_out);
  }
}

/* interp3_base for slots that are points (unsorted), x_out streamed: the
 * output is written in order and not read again soon, so whole 64-byte
 * lines go out by non-temporal stores (no read for ownership of each
 * line). Eight points are three lines: computed into a private buffer,
 * then stored as three double8 (a store of a whole line; element-wise
 * non-temporal stores were 17x slower on PoCL). The partial lines at a
 * run's ends take ordinary stores; the host launches this only where x_out
 * starts on a 64-byte boundary. Same arithmetic as interp3_base. */
#define INTERP3_BASE_POINT(q)                                                          \
  do {                                                                                 \
    int c_ = cell[q];                                                                  \
    double3 acc_ = (double3)(0.0);                                                     \
    if (c_ >= 0) acc_ = trilinear3(vload3(q, xi), f, c_, c_ + 1, 0, n0, 0, (uint)n0 * n1); \
    res_ = BASE3(q) + acc_;                                                            \
  } while (0)
__kernel void interp3_base_nt(const uint npts, const uint run, const int n0, const int n1,
                              __global const int *cell, __global const double *xi,
                              __global const double *f, __global const double *x_in,
                              __global double *x_out) {
  uint q = get_global_id(0) * run, end = min(npts, q + run);
  double3 res_;
  _Pragma("clang loop vectorize(disable) interleave(disable)")
  for (; q < end && (q % 8 || end - q < 8); q++) { /* to a line's start */
    INTERP3_BASE_POINT(q);
    vstore3(res_, q, x_out);
  }
  _Pragma("clang loop vectorize(disable) interleave(disable)")
  for (; q + 8 <= end; q += 8) {
    double buf[24];
    for (uint k = 0; k < 8; k++) {
      INTERP3_BASE_POINT(q + k);
      vstore3(res_, k, buf);
    }
    __global double8 *o = (__global double8 *)(x_out + 3 * (size_t)q);
    __builtin_nontemporal_store(vload8(0, buf), o);
    __builtin_nontemporal_store(vload8(1, buf), o + 1);
    __builtin_nontemporal_store(vload8(2, buf), o + 2);
  }
  _Pragma("clang loop vectorize(disable) interleave(disable)")
  for (; q < end; q++) { /* the last partial line */
    INTERP3_BASE_POINT(q);
    vstore3(res_, q, x_out);
  }
}

/* The 2-D twin of interp3_base. */
__kernel void interp2_base(SLOT_ARGS, const int n0, __global const int *cell,
                           __global const double *xi, __global const double *f,
                           __global const double *x_in, __global double *x_out) {
  FOR_SLOTS(q) {
    SLOT_POINTS(q, p, pin);
    int c = cell[q];
    double2 acc = (double2)(0.0);
    if (c >= 0) {
      uint b = c, s1 = n0;
      double2 t = vload2(q, xi);
      double a0 = 1.0 - t.x, b0 = 1.0 - t.y;
      acc += a0 * b0 * vload2(b, f);
      acc += t.x * b0 * vload2(b + 1, f);
      acc += a0 * t.y * vload2(b + s1, f);
      acc += t.x * t.y * vload2(b + s1 + 1, f);
    }
    vstore2((x_in ? vload2(pin, x_in) : (double2)(0.0)) + acc, p, x_out);
  }
}

/* g[node*dim+c] = sum over the node's (point, weight) entries, in
 * ascending point order, of w * u[point*dim+c]: a gather, so no atomics.
 * Runs of `run` nodes per work-item, as the interpolation's slots. */
__kernel void interp_t(const uint nnodes, const uint run, const int dim, __global const uint *ptr,
                       __global const uint *pt, __global const double *tw, __global const double *u,
                       const uint uoff, __global double *g) {
  const uint npts = nnodes; /* FOR_SLOTS' bound */
  u += uoff; /* a seed read in place (buf_wrap_read) */
  FOR_SLOTS(node) {
    double acc[3] = {0.0, 0.0, 0.0};
    for (uint e = ptr[node]; e < ptr[node + 1]; e++)
      for (int d = 0; d < dim; d++) acc[d] += tw[e] * u[(size_t)pt[e] * dim + d];
    for (int d = 0; d < dim; d++) g[(size_t)node * dim + d] = acc[d];
  }
}

/* interp_t for dim 3 (same order of summation). */
__kernel void interp_t3(const uint nnodes, const uint run, __global const uint *ptr,
                        __global const uint *pt, __global const double *tw,
                        __global const double *u, const uint uoff, __global double *g) {
  const uint npts = nnodes;
  u += uoff;
  FOR_SLOTS(node) {
    double ax = 0.0, ay = 0.0, az = 0.0; /* by component: no 3-vector blends (20 % faster) */
    for (uint e = ptr[node], end = ptr[node + 1]; e < end; e++) {
      __global const double *up = u + (size_t)pt[e] * 3;
      double w = tw[e];
      ax += w * up[0];
      ay += w * up[1];
      az += w * up[2];
    }
    g[(size_t)node * 3] = ax;
    g[(size_t)node * 3 + 1] = ay;
    g[(size_t)node * 3 + 2] = az;
  }
}
