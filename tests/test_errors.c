/* Bad input gets a clear error (code and message), never a crash. */
#include "cgrid_impl.h"
#include "test_util.h"

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_smoother s = NULL;
  int n2[2] = {5, 4}, nz[2] = {0, 4}, nn[3] = {5, -3, 4};
  cgrid_end ends[6] = {0};
  double x[40] = {0};

  T_FAILS(cgrid_smoother_create(ctx, 2, nz, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "axis 0 has 0 nodes");
  T_FAILS(cgrid_smoother_create(ctx, 3, nn, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "axis 1 has -3 nodes");
  T_FAILS(cgrid_smoother_create(ctx, 4, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "dimension must be 2 or 3");
  T_FAILS(cgrid_smoother_create(ctx, 2, n2, x, 39, CGRID_WEIGHT_FD, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "coordinate array has 39 values");
  T_FAILS(cgrid_smoother_create(ctx, 2, n2, NULL, 0, CGRID_WEIGHT_FD, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "needs node coordinates");
  unsigned char mask[20] = {0};
  T_FAILS(cgrid_smoother_create(ctx, 2, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, mask, 19, &s),
          CGRID_ERR_INVALID_ARG, "mask has 19 entries");
  cgrid_end half_periodic[4] = {CGRID_END_PERIODIC, CGRID_END_DIRICHLET, 0, 0};
  T_FAILS(
      cgrid_smoother_create(ctx, 2, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, half_periodic, NULL, 0, &s),
      CGRID_ERR_INVALID_ARG, "periodic at one end only");
  /* all-zero coordinates: coincident nodes under fd */
  T_FAILS(cgrid_smoother_create(ctx, 2, n2, x, 40, CGRID_WEIGHT_FD, ends, NULL, 0, &s),
          CGRID_ERR_DEGENERATE, "coincide");
  x[3] = NAN;
  T_FAILS(cgrid_smoother_create(ctx, 2, n2, x, 40, CGRID_WEIGHT_IDW, ends, NULL, 0, &s),
          CGRID_ERR_NOT_FINITE, "node 1 has a non-finite coordinate");
  T_CHECK(s == NULL, "failed create left a handle");

  T_OK(cgrid_smoother_create(ctx, 2, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s));
  double u[40] = {0};
  T_FAILS(cgrid_smoother_solve(s, 2, u, 39, NULL, NULL), CGRID_ERR_INVALID_ARG,
          "has 39 values; 20 nodes x 2 rhs need 40");
  T_FAILS(cgrid_smoother_solve(s, 0, u, 0, NULL, NULL), CGRID_ERR_INVALID_ARG, "must be >= 1");
  u[2 * 7 + 1] = NAN;
  T_FAILS(cgrid_smoother_solve(s, 2, u, 40, NULL, NULL), CGRID_ERR_NOT_FINITE,
          "node 7, right-hand side 1 is NaN");
  u[2 * 7 + 1] = 0;
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.solver = CGRID_SOLVER_SOR; /* multigrid solves this 20-node grid in one cycle */
  o.max_iters = 3;
  o.rtol = 1e-12;
  o.check_every = 1;
  o.fail_unconverged = 1;
  u[2 * 1] = 1.0; /* node 1 is an edge node next to an unknown */
  T_FAILS(cgrid_smoother_solve(s, 2, u, 40, &o, NULL), CGRID_ERR_NOT_CONVERGED,
          "after 3 iterations");
  cgrid_smoother_destroy(&s);
  T_CHECK(s == NULL, "destroy did not clear the handle");
  T_OK(cgrid_smoother_destroy(&s)); /* destroying NULL is fine */

  cgrid_context bad = NULL;
  T_FAILS(cgrid_context_create("no-such-device-xyz", &bad), CGRID_ERR_NO_DEVICE,
          "unknown device 'no-such-device-xyz'");
  T_CHECK(strstr(cgrid_last_error(), "ref (plain C reference path)") != NULL,
          "the message does not list the available devices: %s", cgrid_last_error());
  T_CHECK(bad == NULL, "failed context create left a handle");
  T_FAILS(cgrid_context_create("999", &bad), CGRID_ERR_NO_DEVICE, "available:");

  /* a device without fp64 is refused with its own code */
  cgrid_device_info fake;
  memset(&fake, 0, sizeof fake);
  snprintf(fake.name, sizeof fake.name, "Fake GPU");
  T_FAILS(cgrid_require_fp64(&fake), CGRID_ERR_NO_FP64, "device 'Fake GPU'");
  fake.fp64 = 1;
  T_OK(cgrid_require_fp64(&fake));

  /* users see no source location; CGRID_DEBUG=1 adds it for developers */
  unsetenv("CGRID_DEBUG");
  T_FAILS(cgrid_smoother_create(ctx, 4, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "CGRID_ERR_INVALID_ARG: smoother dimension must be 2 or 3, got 4");
  T_CHECK(!strstr(cgrid_last_error(), "host/") && !strstr(cgrid_last_error(), ".c:") &&
              !strchr(cgrid_last_error(), '['),
          "a user-facing message names a source location: %s", cgrid_last_error());
  setenv("CGRID_DEBUG", "1", 1);
  T_FAILS(cgrid_smoother_create(ctx, 4, n2, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_INVALID_ARG, "got 4 [invalid argument; host/");
  T_CHECK(strstr(cgrid_last_error(), "smooth.c:") && strstr(cgrid_last_error(), " in "),
          "CGRID_DEBUG=1: no source location: %s", cgrid_last_error());
  unsetenv("CGRID_DEBUG");

  /* codes and messages come from one list */
  for (int c = 0; c < CGRID_STATUS_COUNT; c++) {
    T_CHECK(strncmp(cgrid_status_name((cgrid_status)c), "CGRID_", 6) == 0, "name of %d", c);
    T_CHECK(strlen(cgrid_status_string((cgrid_status)c)) > 3, "message of %d", c);
  }
  T_CHECK(strcmp(cgrid_status_name(CGRID_ERR_NO_FP64), "CGRID_ERR_NO_FP64") == 0, "name table");
  cgrid_context_destroy(&ctx);
  return t_finish("test_errors");
}
