/* float32 device tables: deformation and VJP stay within 1e-6 of the
 * float64 ones (relative to the largest value), and do differ (the float
 * path is the one used). The measured error is in docs/numerics.md. */
#include "model_fixtures.h"

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_geometry g64, g32;
  cgrid_model m64 = fx_airfoil(ctx, 8, NULL, &g64), m32 = fx_airfoil(ctx, 8, NULL, &g32);
  T_OK(cgrid_model_set_table_float32(m32, 1));
  T_OK(cgrid_model_build(m64));
  T_OK(cgrid_model_build(m32));
  T_FAILS(cgrid_model_set_table_float32(m32, 0), CGRID_ERR_STATE, "model is built");
  double D[16], u[402], v64[16], v32[16];
  unsigned long long seed = 3;
  for (int k = 0; k < 16; k++) D[k] = 0.05 * (t_rand(&seed) - 0.5);
  for (int i = 0; i < 402; i++) u[i] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(m64, D, 16));
  T_OK(cgrid_model_deform(m32, D, 16));
  const double *a, *b, *x0;
  T_OK(cgrid_geometry_coords(g64, 1, &a, NULL));
  T_OK(cgrid_geometry_coords(g32, 1, &b, NULL));
  T_OK(cgrid_geometry_coords(g64, 0, &x0, NULL));
  double err = 0, disp = 0;
  for (int i = 0; i < 402; i++) {
    err = fmax(err, fabs(a[i] - b[i]));
    disp = fmax(disp, fabs(a[i] - x0[i]));
  }
  const double *s[1] = {u};
  T_OK(cgrid_model_vjp(m64, 1, &g64, s, v64, 16));
  T_OK(cgrid_model_vjp(m32, 1, &g32, s, v32, 16));
  double verr = t_max_rel_diff(v32, v64, 16);
  printf("float32 tables: deformation error %.3e of the largest displacement %.3e (%.2e), VJP "
         "%.2e relative\n", err, disp, err / disp, verr);
  T_CHECK(err > 0 && err <= 1e-6 * disp, "float32 deformation error %.3e (displacement %.3e)", err,
          disp);
  T_CHECK(verr > 0 && verr <= 1e-6, "float32 VJP relative error %.3e", verr);
  cgrid_model_destroy(&m64);
  cgrid_model_destroy(&m32);
  cgrid_context_destroy(&ctx);
  return t_finish("test_table_f32");
}
