/* The on-disk kernel-binary cache: a second context loads the binary, a
 * corrupted, truncated or foreign entry is detected and rebuilt without
 * failing the run, the switch disables it; a broken kernel source fails
 * with the build log in the message. */
#include <dirent.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

static void entry_path(char *out, size_t n) {
  char sub[300];
  snprintf(sub, sizeof sub, "%s/cgrid", dir);
  DIR *d = opendir(sub);
  out[0] = '\0';
  if (!d) return;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strstr(e->d_name, ".clbin") && !strstr(e->d_name, ".tmp"))
      snprintf(out, n, "%s/%s", sub, e->d_name);
  closedir(d);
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

static void damage(const char *path, int how) {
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

  cgrid_kernel_cache_stats st = use_kernels(1);
  T_CHECK(st.misses == 1 && st.written == 1 && st.hits == 0,
          "cold: misses %d written %d hits %d (expected 1 1 0)", st.misses, st.written, st.hits);
  char path[600];
  entry_path(path, sizeof path);
  T_CHECK(path[0] != '\0', "no cache entry written under %s/cgrid", dir);

  st = use_kernels(1);
  T_CHECK(st.hits == 1 && st.misses == 0 && st.written == 0,
          "warm: hits %d misses %d written %d (expected 1 0 0)", st.hits, st.misses, st.written);

  for (int how = 0; how < 3; how++) {
    damage(path, how);
    st = use_kernels(1);
    T_CHECK(st.rejected == 1 && st.misses == 1 && st.written == 1 && st.hits == 0,
            "damage %d: rejected %d misses %d written %d hits %d (expected 1 1 1 0)", how,
            st.rejected, st.misses, st.written, st.hits);
    st = use_kernels(1);
    T_CHECK(st.hits == 1, "after rebuild %d the entry does not load (hits %d)", how, st.hits);
  }

  unlink(path);
  st = use_kernels(0);
  T_CHECK(st.hits == 0 && st.written == 0, "disabled cache: hits %d written %d", st.hits,
          st.written);
  entry_path(path, sizeof path);
  T_CHECK(path[0] == '\0', "disabled cache still wrote %s", path);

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
  cgrid_smoother s = NULL;
  T_FAILS(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, NULL, 0, &s),
          CGRID_ERR_BUILD, "CL_BUILD_PROGRAM_FAILURE in clBuildProgram(smooth)");
  T_CHECK(strstr(cgrid_last_error(), "undefined_name") != NULL,
          "build log missing from the message: %s", cgrid_last_error());
  T_CHECK(s == NULL, "failed create left a handle");
  cgrid_context_destroy(&ctx);
  unsetenv("CGRID_KERNEL_DIR");
  char cmd[400];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) fprintf(stderr, "warning: could not remove %s\n", dir);
  return t_finish("test_kernel_cache");
}
