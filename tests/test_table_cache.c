/* The table cache: the second build is a load (no solve), a flipped byte or
 * a truncated file is detected and rebuilt, a changed station, tolerance
 * or multigrid precision misses, two processes building the same table at once both succeed with
 * identical tables, and the least recently used entries are evicted. */
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "model_fixtures.h"

static char dir[256];

static int entries(char *last, size_t n) {
  DIR *d = opendir(dir);
  int count = 0;
  struct dirent *e;
  while (d && (e = readdir(d)))
    if (strstr(e->d_name, ".tbl") && !strstr(e->d_name, ".tmp")) {
      count++;
      if (last) snprintf(last, n, "%s/%s", dir, e->d_name);
    }
  if (d) closedir(d);
  return count;
}

/* Build the airfoil model; copy its table out; return the cache stats. */
static cgrid_kernel_cache_stats build_prec(cgrid_context ctx, int nvar, double rtol, int mg_f32,
                                           double *T) {
  cgrid_grid g;
  cgrid_model m = fx_airfoil(ctx, nvar, &g, NULL);
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = rtol;
  o.mg_f32 = mg_f32;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  T_OK(cgrid_model_build(m));
  const double *t;
  size_t nn;
  int ncol;
  T_OK(cgrid_grid_table(g, &t, &nn, &ncol));
  if (T) memcpy(T, t, nn * ncol * 2 * sizeof(double));
  cgrid_kernel_cache_stats st;
  T_OK(cgrid_model_table_cache_stats(m, &st));
  cgrid_model_destroy(&m);
  return st;
}

static cgrid_kernel_cache_stats build(cgrid_context ctx, int nvar, double rtol, double *T) {
  return build_prec(ctx, nvar, rtol, 0, T);
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-tcache-XXXXXX");
  if (!mkdtemp(dir)) return 1;
  setenv("CGRID_TABLE_CACHE_DIR", dir, 1);
  unsetenv("CGRID_TABLE_CACHE");
  unsetenv("CGRID_TABLE_CACHE_MAX_MB");
  cgrid_context ctx = t_context();
  const size_t tsize = 231 * 16 * 2;
  double *T1 = malloc(tsize * sizeof(double)), *T2 = malloc(tsize * sizeof(double));

  cgrid_kernel_cache_stats st = build(ctx, 8, 1e-10, T1);
  T_CHECK(st.misses == 1 && st.written == 1 && st.hits == 0, "cold: misses %d written %d hits %d",
          st.misses, st.written, st.hits);
  st = build(ctx, 8, 1e-10, T2);
  T_CHECK(st.hits == 1 && st.written == 0, "warm: hits %d written %d (expected a load)", st.hits,
          st.written);
  T_CHECK(!memcmp(T1, T2, tsize * sizeof(double)), "loaded table differs from the built one");

  char path[600];
  T_CHECK(entries(path, sizeof path) == 1, "expected one cache entry");
  for (int how = 0; how < 2; how++) {
    if (how == 0) { /* flip a byte in the payload */
      int fd = open(path, O_RDWR);
      unsigned char c;
      T_CHECK(pread(fd, &c, 1, 200) == 1, "read");
      c ^= 0x10;
      T_CHECK(pwrite(fd, &c, 1, 200) == 1, "write");
      close(fd);
    } else {
      struct stat sb;
      stat(path, &sb);
      T_CHECK(truncate(path, sb.st_size - 9) == 0, "truncate");
    }
    memset(T2, 0, tsize * sizeof(double));
    st = build(ctx, 8, 1e-10, T2);
    T_CHECK(st.rejected == 1 && st.written == 1 && st.hits == 0,
            "damage %d: rejected %d written %d hits %d", how, st.rejected, st.written, st.hits);
    T_CHECK(!memcmp(T1, T2, tsize * sizeof(double)), "damage %d: rebuilt table differs", how);
  }
  /* a changed station list or tolerance is another table */
  st = build(ctx, 7, 1e-10, NULL);
  T_CHECK(st.hits == 0 && st.written == 1, "changed stations hit the cache");
  st = build(ctx, 8, 1e-9, NULL);
  T_CHECK(st.hits == 0 && st.written == 1, "changed tolerance hit the cache");
  st = build_prec(ctx, 8, 1e-10, -1, NULL); /* double cycles: other last digits */
  T_CHECK(st.hits == 0 && st.written == 1, "double multigrid hit the mixed-precision entry");
  st = build_prec(ctx, 8, 1e-10, 1, NULL); /* 1 and the default 0 are the same solve */
  T_CHECK(st.hits == 1 && st.written == 0, "mg_f32 1 missed the default's entry");
  T_CHECK(entries(NULL, 0) == 4, "expected 4 entries, found %d", entries(NULL, 0));

  /* two processes (the cgrid command) build one table at the same time in
   * an empty folder: both succeed, one entry, the same table */
  char sub[300], yaml[400], cmd[2000];
  snprintf(sub, sizeof sub, "%s/race", dir);
  snprintf(yaml, sizeof yaml, "%s/af.yaml", dir);
  FILE *y = fopen(yaml, "w");
  fprintf(y, "solver: {rtol: 1.0e-10}\ngeometries:\n  - {name: airfoil, naca: \"0012\"}\n"
             "control_grids:\n  - name: box\n    dims: [21, 11]\n"
             "    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n    faces:\n"
             "      jmin: {type: design, even: 8, direction: [0, 1]}\n"
             "      jmax: {type: design, even: 8, direction: [0, 1]}\n");
  fclose(y);
  snprintf(cmd, sizeof cmd,
           "CGRID_TABLE_CACHE_DIR='%s' sh -c '\"%s\" build \"%s\" >/dev/null 2>&1 & "
           "\"%s\" build \"%s\" >/dev/null 2>&1 & wait $!; a=$?; wait; exit $a'",
           sub, CGRID_CLI, yaml, CGRID_CLI, yaml);
  T_CHECK(system(cmd) == 0, "concurrent 'cgrid build' runs failed: %s", cmd);
  snprintf(cmd, sizeof cmd, "CGRID_TABLE_CACHE_DIR='%s' \"%s\" build \"%s\" >/dev/null 2>&1",
           sub, CGRID_CLI, yaml);
  T_CHECK(system(cmd) == 0, "a third build failed");
  setenv("CGRID_TABLE_CACHE_DIR", sub, 1);
  int n_race = 0;
  DIR *dr = opendir(sub);
  struct dirent *de;
  while (dr && (de = readdir(dr))) n_race += strstr(de->d_name, ".tbl") && !strstr(de->d_name, "tmp");
  if (dr) closedir(dr);
  T_CHECK(n_race == 1, "concurrent builds left %d entries, expected 1", n_race);
  st = build(ctx, 8, 1e-10, T2); /* the same key as the case: loads it */
  T_CHECK(st.hits == 1, "the concurrently written entry does not load (hits %d)", st.hits);
  T_CHECK(!memcmp(T1, T2, tsize * sizeof(double)), "concurrently built table differs");
  setenv("CGRID_TABLE_CACHE_DIR", dir, 1);

  /* eviction: a cap of about one entry keeps only the newest */
  struct stat sb;
  entries(path, sizeof path);
  stat(path, &sb);
  char cap[64];
  snprintf(cap, sizeof cap, "%.6f", 1.5 * sb.st_size / 1048576.0);
  setenv("CGRID_TABLE_CACHE_MAX_MB", cap, 1);
  struct timespec old[2] = {{1000000, 0}, {1000000, 0}};
  DIR *d = opendir(dir);
  struct dirent *e;
  while ((e = readdir(d))) /* age every existing entry */
    if (strstr(e->d_name, ".tbl")) {
      char p[600];
      snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
      utimensat(AT_FDCWD, p, old, 0);
    }
  closedir(d);
  st = build(ctx, 5, 1e-10, NULL);
  T_CHECK(st.written == 1 && entries(NULL, 0) == 1, "eviction left %d entries (cap %s MB)",
          entries(NULL, 0), cap);
  unsetenv("CGRID_TABLE_CACHE_MAX_MB");

  /* the switch */
  setenv("CGRID_TABLE_CACHE", "0", 1);
  st = build(ctx, 6, 1e-10, NULL);
  T_CHECK(st.written == 0 && st.hits == 0 && st.misses == 0, "disabled cache was used");
  free(T1);
  free(T2);
  cgrid_context_destroy(&ctx);
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (!t_failures && system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return t_finish("test_table_cache");
}
