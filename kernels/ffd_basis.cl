/* The 1-D basis of a free-form deformation lattice, shared by the host
 * (host/ffd.c includes this file) and the OpenCL program "ffd" (this source
 * is put in front of kernels/ffd.cl): one definition, the same operations
 * in the same order on every path. Valid C99 and OpenCL C. n control
 * points, t in [0,1]; basis 0: Bernstein of degree n-1; 1: uniform clamped
 * B-spline of degree p. */
#ifndef CGRID_FFD_FN
#define CGRID_FFD_FN inline
#endif
#define CGRID_FFD_MAX_CP 64

CGRID_FFD_FN void cgrid_ffd_basis1d_impl(int basis, int n, int p, double t, double *b) {
  if (basis == 0) { /* degree n-1, de Casteljau recurrence */
    b[0] = 1.0;
    for (int d = 1; d < n; d++) {
      b[d] = t * b[d - 1];
      for (int i = d - 1; i > 0; i--) b[i] = (1.0 - t) * b[i] + t * b[i - 1];
      b[0] = (1.0 - t) * b[0];
    }
    return;
  }
  /* clamped uniform B-spline (The NURBS Book, A2.2) */
  int m = n - p, span = p + (int)(t * m);
  if (span > n - 1) span = n - 1;
  if (span < p) span = p;
  double N[CGRID_FFD_MAX_CP], left[CGRID_FFD_MAX_CP], right[CGRID_FFD_MAX_CP];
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
