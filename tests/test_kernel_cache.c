/* The on-disk kernel-binary cache: a run writes the entry of a program it
 * built (PoCL: leaves it to PoCL's own cache), cgrid_context_build_kernels
 * writes every program's, a second context loads the binary, a corrupted,
 * truncated or foreign entry is detected and rebuilt without failing the
 * run, the switch disables it; a broken kernel source fails with the build
 * log in the message. Programs are built when first used: a small model's
 * build on a CPU device (its table solved on the host) builds none, its
 * deformation one. */
#include <dirent.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

/* The cache entries: how many; each one's path to fn. */
static int entries(void (*fn)(const char *path, int how), int how) {
  char sub[300], path[600];
  snprintf(sub, sizeof sub, "%s/cgrid", dir);
  DIR *d = opendir(sub);
  if (!d) return 0;
  int count = 0;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strstr(e->d_name, ".clbin") && !strstr(e->d_name, ".tmp")) {
      count++;
      snprintf(path, sizeof path, "%s/%s", sub, e->d_name);
      if (fn) fn(path, how);
    }
  closedir(d);
  return count;
}

static void remove_entry(const char *path, int how) {
  (void)how;
  unlink(path);
}

/* Whether ctx's driver keeps its own kernel cache, so that runs leave
 * entries to it (PoCL, unless POCL_KERNEL_CACHE=0). */
static int driver_caches(cgrid_context ctx) {
  const char *e = getenv("POCL_KERNEL_CACHE");
  for (int i = 0; i < cgrid_device_count(); i++) {
    cgrid_device_info d;
    if (!cgrid_device_get_info(i, &d) && !strcmp(d.name, cgrid_context_device_name(ctx)))
      return strstr(d.platform, "Portable Computing Language") && !(e && !strcmp(e, "0"));
  }
  return 0;
}

/* Every program built and written in a new context: returns its stats. */
static cgrid_kernel_cache_stats warm(int *nprog) {
  cgrid_context ctx = t_opencl_context();
  T_OK(cgrid_context_build_kernels(ctx, nprog));
  cgrid_kernel_cache_stats st;
  T_OK(cgrid_context_kernel_cache_stats(ctx, &st));
  cgrid_context_destroy(&ctx);
  return st;
}

/* Programs a new context has built or loaded after a model's build and
 * after its deformation: the demo's 21x11 grid, 16 columns. */
static void lazy_programs(int *after_build, int *after_deform) {
  cgrid_context ctx = t_opencl_context();
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_model_set_table_cache(m, 0));
  int n[2] = {21, 11};
  double lo[2] = {-0.25, -0.3}, hi[2] = {1.25, 0.3}, up[2] = {0, 1}, x[2] = {0.5, 0.01};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMIN, 8));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 8));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 2, 1, x, 2, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  cgrid_kernel_cache_stats st;
  T_OK(cgrid_context_kernel_cache_stats(ctx, &st));
  *after_build = st.hits + st.misses;
  double D[16] = {0.01};
  T_OK(cgrid_model_deform(m, D, 16));
  T_OK(cgrid_context_kernel_cache_stats(ctx, &st));
  *after_deform = st.hits + st.misses;
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
}

/* Build the smoothing program in a new context; return its cache stats
 * and check the solve still gives the reference numbers. */
static cgrid_kernel_cache_stats use_kernels(int enable) {
  cgrid_context ctx = t_opencl_context();
  if (!enable) T_OK(cgrid_context_set_kernel_cache(ctx, 0));
  int n[2] = {6, 5};
  cgrid_end ends[4] = {0};
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s));
  double u[30];
  for (int q = 0; q < 30; q++) u[q] = 1.5;
  for (int q = 7; q < 23; q++) u[q] = (q % 6 && q % 6 != 5) ? 0 : 1.5;
  T_OK(cgrid_smoother_solve(s, 1, u, 30, NULL, NULL));
  T_CHECK(fabs(u[14] - 1.5) < 1e-9, "solve after cache use gave %.17g, expected 1.5", u[14]);
  cgrid_kernel_cache_stats st;
  T_OK(cgrid_context_kernel_cache_stats(ctx, &st));
  cgrid_smoother_destroy(&s);
  cgrid_context_destroy(&ctx);
  return st;
}

static void damage(const char *path, int how) { /* every entry: the one loaded among them */
  FILE *f = fopen(path, "r+b");
  T_CHECK(f != NULL, "cannot open cache entry %s", path);
  if (!f) return;
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  if (how == 0) { /* flip a byte in the middle of the binary */
    fseek(f, len / 2, SEEK_SET);
    int c = fgetc(f);
    fseek(f, len / 2, SEEK_SET);
    fputc(c ^ 0x5a, f);
    fclose(f);
  } else if (how == 1) { /* truncate */
    fclose(f);
    T_CHECK(truncate(path, len / 3) == 0, "truncate failed");
  } else { /* a foreign file under the same name */
    fseek(f, 0, SEEK_SET);
    fputs("not a cgrid kernel cache entry at all", f);
    fclose(f);
  }
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-kcache-XXXXXX");
  T_CHECK(mkdtemp(dir) != NULL, "mkdtemp failed");
  setenv("XDG_CACHE_HOME", dir, 1);
  unsetenv("CGRID_KERNEL_CACHE");
  unsetenv("CGRID_KERNEL_DIR");

  unsetenv("CGRID_HOST_TABLES");

  /* a cold run: the one program it uses, written unless the driver keeps it */
  cgrid_kernel_cache_stats st = use_kernels(1);
  cgrid_context probe = t_opencl_context();
  int left = driver_caches(probe);
  cgrid_context_destroy(&probe);
  T_CHECK(st.misses == 1 && st.hits == 0 && st.written == !left && st.deferred == left,
          "cold: misses %d hits %d written %d deferred %d (expected 1 0 %d %d)", st.misses, st.hits,
          st.written, st.deferred, !left, left);
  T_CHECK(entries(NULL, 0) == !left, "cold: %d entries, expected %d", entries(NULL, 0), !left);

  /* build_kernels: every program written, whatever the driver */
  int np = 0;
  st = warm(&np);
  T_CHECK(np > 1 && st.hits + st.misses == np && st.written == st.misses && st.deferred == 0,
          "warm: %d programs, hits %d misses %d written %d deferred %d", np, st.hits, st.misses,
          st.written, st.deferred);
  T_CHECK(entries(NULL, 0) == np, "warm: %d entries for %d programs", entries(NULL, 0), np);
  st = warm(&np);
  T_CHECK(st.hits == np && st.misses == 0 && st.written == 0,
          "warm again: hits %d misses %d written %d (expected %d 0 0)", st.hits, st.misses,
          st.written, np);

  st = use_kernels(1);
  T_CHECK(st.hits == 1 && st.misses == 0 && st.written == 0,
          "warm: hits %d misses %d written %d (expected 1 0 0)", st.hits, st.misses, st.written);

  for (int how = 0; how < 3; how++) {
    entries(damage, how);
    st = use_kernels(1);
    T_CHECK(st.rejected == 1 && st.misses == 1 && st.written == !left && st.hits == 0,
            "damage %d: rejected %d misses %d written %d hits %d (expected 1 1 %d 0)", how,
            st.rejected, st.misses, st.written, st.hits, !left);
    st = warm(&np);
    T_CHECK(st.written >= 1, "damage %d: build_kernels rewrote %d entries", how, st.written);
    st = use_kernels(1);
    T_CHECK(st.hits == 1, "after rebuild %d the entry does not load (hits %d)", how, st.hits);
  }

  entries(remove_entry, 0);
  st = use_kernels(0);
  T_CHECK(st.hits == 0 && st.written == 0 && st.deferred == 0,
          "disabled cache: hits %d written %d deferred %d", st.hits, st.written, st.deferred);
  T_CHECK(entries(NULL, 0) == 0, "disabled cache still wrote %d entries", entries(NULL, 0));

  /* laziness: no program for a small model's build (the table on the
   * host), one (interpolation) for its deformation */
  int built, deformed;
  lazy_programs(&built, &deformed);
  T_CHECK(built == 0 && deformed == 1,
          "programs after a small model's build %d (expected 0), after its deformation %d "
          "(expected 1)",
          built, deformed);
  setenv("CGRID_HOST_TABLES", "0", 1); /* the table on the device: its one program */
  lazy_programs(&built, &deformed);
  T_CHECK(built == 1 && deformed == 2,
          "device table: programs after build %d, deformation %d (expected 1 2)", built, deformed);
  unsetenv("CGRID_HOST_TABLES");

  /* A kernel that does not compile: CGRID_ERR_BUILD, error name, log. */
  char kdir[300], kfile[400];
  snprintf(kdir, sizeof kdir, "%s/kernels", dir);
  mkdir(kdir, 0755);
  snprintf(kfile, sizeof kfile, "%s/smooth.cl", kdir);
  FILE *f = fopen(kfile, "w");
  fputs("__kernel void jacobi(__global double *u) { u[0] = undefined_name; }\n", f);
  fclose(f);
  setenv("CGRID_KERNEL_DIR", kdir, 1);
  cgrid_context ctx = t_opencl_context();
  int n[2] = {4, 4};
  cgrid_end ends[4] = {0};
  cgrid_smoother s = NULL; /* its kernels are built at the first sweep */
  T_OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s));
  double u[16] = {1};
  T_FAILS(cgrid_smoother_solve(s, 1, u, 16, NULL, NULL), CGRID_ERR_BUILD,
          "CL_BUILD_PROGRAM_FAILURE in clBuildProgram(smooth)");
  T_CHECK(strstr(cgrid_last_error(), "undefined_name") != NULL,
          "build log missing from the message: %s", cgrid_last_error());
  cgrid_smoother_destroy(&s);
  cgrid_context_destroy(&ctx);
  unsetenv("CGRID_KERNEL_DIR");
  char cmd[400];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) fprintf(stderr, "warning: could not remove %s\n", dir);
  return t_finish("test_kernel_cache");
}
