/* Gallery demo ffd-vs-cgrid: with as many variables each, a control grid and
 * an FFD lattice make the same large deformation of NACA 0012 (paper Fig. 3
 * and section II: "large deformations can be obtained with no tangling of
 * the control grid, which could happen with free-form deformation"). The
 * control grid's design is the one shown; the lattice's is the least-squares
 * fit to the shape it made (truncated SVD, the rule of cgrid_model_fit).
 * Both move a background mesh of the box, whose cells are rated for
 * folding; the lattice is rated by cgrid_ffd_folding. */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "demo_gallery.h"

enum { NAF = 201, NVAR = 8, MI = 61, MJ = 25, LI = 4, LJ = 4, LK = 2 };
static const double BOX_LO[2] = {-0.25, -0.3}, BOX_HI[2] = {1.25, 0.3};

/* Cell quality of an MI x MJ point lattice (dim-D coordinates, components 0
 * and 1), deformed against original: per cell the smallest ratio of its four
 * corner triangles' signed areas; *ninv cells at or below 0. */
static double rate_mesh(const double *x0, const double *x1, int dim, size_t *ninv) {
  double worst = INFINITY;
  *ninv = 0;
  for (int j = 0; j + 1 < MJ; j++)
    for (int i = 0; i + 1 < MI; i++) {
      const int c[4] = {i + MI * j, i + 1 + MI * j, i + 1 + MI * (j + 1), i + MI * (j + 1)};
      double r = INFINITY;
      for (int q = 0; q < 4; q++) {
        const int a = c[q], b = c[(q + 1) % 4], d = c[(q + 3) % 4];
        double area[2];
        for (int s = 0; s < 2; s++) {
          const double *x = s ? x1 : x0;
          area[s] = (x[dim * b] - x[dim * a]) * (x[dim * d + 1] - x[dim * a + 1]) -
                    (x[dim * b + 1] - x[dim * a + 1]) * (x[dim * d] - x[dim * a]);
        }
        r = fmin(r, area[1] / area[0]);
      }
      *ninv += !(r > 0);
      worst = fmin(worst, r);
    }
  return worst;
}

/* The background mesh: MI x MJ points over the box, layers at z = 0, 1
 * when dim is 3. */
static void mesh_points(int dim, double *x) {
  for (int l = 0; l < (dim == 3 ? 2 : 1); l++)
    for (int j = 0; j < MJ; j++)
      for (int i = 0; i < MI; i++) {
        double *p = x + dim * (i + MI * (j + MJ * l));
        p[0] = BOX_LO[0] + (BOX_HI[0] - BOX_LO[0]) * i / (MI - 1);
        p[1] = BOX_LO[1] + (BOX_HI[1] - BOX_LO[1]) * j / (MJ - 1);
        if (dim == 3) p[2] = l;
      }
}

typedef struct {
  double worst;
  size_t ninv;
} rating;

int demo_ffd_vs_cgrid(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model mc = NULL, mf = NULL;
  gal_out o = {0};
  double *J = NULL, *A = NULL, *Df = NULL;
  static double af[2 * NAF], slab[6 * NAF], m2[2 * MI * MJ], m3[6 * MI * MJ];
  TRY("airfoil", cgrid_naca4("0012", NAF, af));
  TRY("device", cgrid_context_create(device, &ctx));
  /* the control grid: demo naca0012's grid and design, four times larger */
  TRY("model", cgrid_model_create(ctx, &mc));
  cgrid_geometry ga, gm;
  mesh_points(2, m2);
  TRY("geometry", cgrid_geometry_create(mc, "airfoil", 2, NAF, af, 2 * NAF, &ga));
  TRY("mesh", cgrid_geometry_create(mc, "mesh", 2, MI * MJ, m2, 2 * MI * MJ, &gm));
  int n[2] = {21, 11};
  const double up[3] = {0, 1, 0};
  cgrid_grid g;
  TRY("grid", cgrid_grid_create_box(mc, "box", 2, n, BOX_LO, BOX_HI, NULL, &g));
  TRY("grid", cgrid_grid_set_face_even(g, CGRID_JMIN, NVAR));
  TRY("grid", cgrid_grid_set_face_even(g, CGRID_JMAX, NVAR));
  TRY("grid", cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  TRY("grid", cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  TRY("associate", cgrid_model_associate(mc, g, ga, 1));
  TRY("associate", cgrid_model_associate(mc, g, gm, 1));
  TRY("build", cgrid_model_build(mc));
  double Dc[2 * NVAR];
  const double scale = 4;
  for (int k = 0; k < 2 * NVAR; k++) {
    double s = (k % NVAR + 1.0) / (NVAR + 1);
    Dc[k] = scale * (k < NVAR ? 0.03 : 0.06) * sin(M_PI * s) * (1 - 0.5 * s);
  }
  TRY("deform", cgrid_model_deform(mc, Dc, 2 * NVAR));
  const double *xa1, *xm1;
  TRY("coordinates", cgrid_geometry_coords(ga, 1, &xa1, NULL));
  TRY("coordinates", cgrid_geometry_coords(gm, 1, &xm1, NULL));
  rating rc_mesh;
  rc_mesh.worst = rate_mesh(m2, xm1, 2, &rc_mesh.ninv);
  double gq0, gq1;
  size_t gcell;
  TRY("grid quality", cgrid_grid_quality(g, &gq0, &gcell));

  /* the lattice: 4x4x2 control points in the same box (z 0..1), as many
   * variables: the vertical displacement of each (i, j), both layers */
  TRY("model", cgrid_model_create(ctx, &mf));
  for (int l = 0; l < 2; l++)
    for (int p = 0; p < NAF; p++) {
      double *x = slab + 3 * (p + NAF * l);
      x[0] = af[2 * p], x[1] = af[2 * p + 1], x[2] = l;
    }
  mesh_points(3, m3);
  cgrid_geometry fa, fm;
  TRY("geometry", cgrid_geometry_create(mf, "airfoil", 3, 2 * NAF, slab, 6 * NAF, &fa));
  TRY("mesh", cgrid_geometry_create(mf, "mesh", 3, 2 * MI * MJ, m3, 6 * MI * MJ, &fm));
  const int ln[3] = {LI, LJ, LK};
  const double org[3] = {BOX_LO[0], BOX_LO[1], 0},
               len[3] = {BOX_HI[0] - BOX_LO[0], BOX_HI[1] - BOX_LO[1], 1}, rot[3] = {0, 0, 0};
  cgrid_ffd f;
  TRY("lattice", cgrid_ffd_create(mf, "ffd", ln, org, len, rot, &f));
  TRY("associate", cgrid_model_associate_ffd(mf, f, fa));
  TRY("associate", cgrid_model_associate_ffd(mf, f, fm));
  TRY("build", cgrid_model_build(mf));
  int ndvf, k0, nf;
  TRY("design variables", cgrid_model_num_dvs(mf, &ndvf));
  TRY("design variables", cgrid_ffd_first_dv(f, &k0, &nf));
  const int ncp = LI * LJ * LK, nv = LI * LJ, rows = 6 * NAF;
  J = malloc((size_t)rows * ndvf * sizeof(double));
  A = calloc((size_t)rows * nv, sizeof(double));
  Df = calloc(ndvf, sizeof(double));
  double b[6 * NAF], sv[LI * LJ];
  if (!J || !A || !Df) {
    rc = cli_fail("demo", "memory", CGRID_ERR_OUT_OF_MEMORY);
    goto done;
  }
  TRY("jacobian", cgrid_model_jacobian(mf, fa, J, (size_t)rows * ndvf));
  /* y of control point (i,j,k): k0 + ncp + (i LJ + j) LK + k (component-major, k fastest);
   * the y displacement is in unit-box coordinates */
  for (int r = 0; r < rows; r++)
    for (int v = 0; v < nv; v++)
      for (int k = 0; k < LK; k++)
        A[(size_t)r * nv + v] += J[(size_t)r * ndvf + k0 + ncp + v * LK + k];
  for (int l = 0; l < 2; l++)
    for (int p = 0; p < NAF; p++)
      for (int c = 0; c < 3; c++)
        b[3 * (p + NAF * l) + c] =
            (c == 1 ? xa1[2 * p + 1] : slab[3 * (p + NAF * l) + c]) - slab[3 * (p + NAF * l) + c];
  lapack_int rank;
  lapack_int info =
      LAPACKE_dgelss(LAPACK_ROW_MAJOR, rows, nv, 1, A, nv, b, 1, sv, CGRID_FIT_RCOND, &rank);
  if (info) {
    fprintf(stderr, "cgrid demo: ffd-vs-cgrid: least squares failed (dgelss info %d)\n", (int)info);
    rc = CLI_FAIL;
    goto done;
  }
  for (int v = 0; v < nv; v++)
    for (int k = 0; k < LK; k++) Df[k0 + ncp + v * LK + k] = b[v];
  TRY("deform", cgrid_model_deform(mf, Df, ndvf));
  const double *fa1, *fm1;
  TRY("coordinates", cgrid_geometry_coords(fa, 1, &fa1, NULL));
  TRY("coordinates", cgrid_geometry_coords(fm, 1, &fm1, NULL));
  rating rf_mesh;
  rf_mesh.worst = rate_mesh(m3, fm1, 3, &rf_mesh.ninv);
  size_t lneg;
  double lloc[3], ldet;
  TRY("folding", cgrid_ffd_folding(f, Df, ndvf, &lneg, lloc, &ldet));
  double fit2 = 0, dmax = 0;
  for (int p = 0; p < NAF; p++) {
    fit2 += pow(fa1[3 * p] - xa1[2 * p], 2) + pow(fa1[3 * p + 1] - xa1[2 * p + 1], 2);
    dmax = fmax(dmax, fabs(xa1[2 * p + 1] - af[2 * p + 1]));
  }
  TRY("grid quality", cgrid_grid_quality(g, &gq1, &gcell)); /* the grid after the deform */

  if ((rc = gal_begin(&o, "ffd-vs-cgrid", out))) goto done;
  static size_t row_idx[MJ][MI];
  gal_curve c[2 + MJ];
  const double grey[3] = {0.55, 0.55, 0.75}, blue[3] = {0.1, 0.3, 0.85};
  for (int j = 0; j < MJ; j++) { /* the FFD-deformed mesh rows, faint */
    for (int i = 0; i < MI; i++) row_idx[j][i] = i + MI * j;
    c[j] = (gal_curve){.x0 = m3,
                       .x1 = fm1,
                       .dim = 3,
                       .a = 0,
                       .b = 1,
                       .line = 1,
                       .n = MI,
                       .idx = row_idx[j],
                       .rgb = grey,
                       .no_original = 1,
                       .width = 0.8};
  }
  c[MJ] = (gal_curve){.x0 = slab,
                      .x1 = fa1,
                      .dim = 3,
                      .a = 0,
                      .b = 1,
                      .line = 1,
                      .n = NAF,
                      .rgb = blue,
                      .width = 4};
  c[MJ + 1] = (gal_curve){.x0 = af,
                          .x1 = xa1,
                          .dim = 2,
                          .a = 0,
                          .b = 1,
                          .line = 1,
                          .n = NAF,
                          .no_original = 1,
                          .width = 1.5};
  char title[200];
  snprintf(title, sizeof title,
           "cgrid demo ffd-vs-cgrid: %d variables each; folded mesh cells: control grid %zu, "
           "FFD %zu",
           2 * NVAR, rc_mesh.ninv, rf_mesh.ninv);
  if ((rc = gal_picture_curves(o.png_tmp, title,
                               "dashed: NACA 0012; red: control grid; blue: FFD fit to it; grey: "
                               "the FFD-deformed mesh rows",
                               2 + MJ, c)))
    goto done;
  json_t *j = json_pack(
      "{s:s,s:s,s:s,s:f,s:{s:i,s:s,s:i,s:i,s:f,s:f,s:f},s:{s:i,s:s,s:i,s:f,s:i,s:i,s:f,s:i,"
      "s:f,s:f}}",
      "demo", "ffd-vs-cgrid", "paper", "Fig. 3, section II", "device",
      cgrid_context_device_name(ctx), "largest_displacement", dmax, "cgrid", "variables", 2 * NVAR,
      "layout", "21x11 grid, 8 + 8 vertical variables (demo naca0012's, x4)", "mesh_cells",
      (MI - 1) * (MJ - 1), "mesh_folded_cells", (int)rc_mesh.ninv, "mesh_min_ratio", rc_mesh.worst,
      "grid_min_ratio_before", gq0, "grid_min_ratio_after", gq1, "ffd", "variables", nv, "layout",
      "4x4x2 Bernstein lattice, vertical displacement of each (i, j) on both layers", "mesh_cells",
      (MI - 1) * (MJ - 1), "mesh_min_ratio", rf_mesh.worst, "mesh_folded_cells", (int)rf_mesh.ninv,
      "fit_rank", (int)rank, "fit_rms", sqrt(fit2 / NAF), "lattice_folded_samples", (int)lneg,
      "lattice_min_det", ldet, "lattice_first_fold_u", lloc[0]);
  json_object_set_new(j, "folding_found",
                      json_pack("{s:b,s:b}", "cgrid", rc_mesh.ninv > 0 || gq1 <= 0, "ffd",
                                rf_mesh.ninv > 0 || lneg > 0));
  rc = gal_finish(&o, j);
done:
  gal_end(&o);
  free(J);
  free(A);
  free(Df);
  cgrid_model_destroy(&mc);
  cgrid_model_destroy(&mf);
  cgrid_context_destroy(&ctx);
  return rc;
}
