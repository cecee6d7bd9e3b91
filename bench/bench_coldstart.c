/* First run against later runs: the `cgrid demo` binary with an empty
 * kernel-binary cache ($XDG_CACHE_HOME) and an empty PoCL cache
 * ($POCL_CACHE_DIR), fresh temporary folders each time, then again on the
 * folders that run filled; $CGRID_BENCH_SAMPLES pairs, cold and warm
 * interleaved. Wall time of the process, and the demo's own table-build
 * and deformation times; the target is a first run at most 2 s slower.
 * Optional argument: the cgrid binary. JSON lines. */
#define _XOPEN_SOURCE 700
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench_util.h"

#ifndef CGRID_CLI
#define CGRID_CLI "cgrid"
#endif

typedef struct {
  double wall, table, deform;
} run_times;

/* One `cgrid demo -o dir/out` with the caches in dir; its stdout read for
 * the demo's "times" line. */
static int run_demo(const char *cgrid, const char *dir, run_times *t) {
  char xdg[600], pocl[600], out[600];
  snprintf(xdg, sizeof xdg, "%s/xdg", dir);
  snprintf(pocl, sizeof pocl, "%s/pocl", dir);
  snprintf(out, sizeof out, "%s/out", dir);
  int fd[2];
  if (pipe(fd)) return -1;
  double t0 = b_now();
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setenv("XDG_CACHE_HOME", xdg, 1);
    setenv("POCL_CACHE_DIR", pocl, 1);
    dup2(fd[1], 1);
    close(fd[0]);
    close(fd[1]);
    execl(cgrid, cgrid, "demo", "-o", out, (char *)NULL);
    _exit(127);
  }
  close(fd[1]);
  FILE *f = fdopen(fd[0], "r");
  char line[512];
  t->table = t->deform = -1;
  while (f && fgets(line, sizeof line, f)) {
    const char *p = strstr(line, "table build");
    const char *q = strstr(line, "deform");
    if (p && q) {
      sscanf(p, "table build %lf", &t->table);
      sscanf(q, "deform %lf", &t->deform);
    }
  }
  if (f) fclose(f);
  int status = 0;
  waitpid(pid, &status, 0);
  t->wall = b_now() - t0;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 && t->table >= 0 ? 0 : -1;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw) {
  (void)sb;
  (void)flag;
  (void)ftw;
  return remove(path);
}

int main(int argc, char **argv) {
  const char *cgrid = argc > 1 ? argv[1] : CGRID_CLI;
  int n = b_samples();
  cgrid_context ctx;
  if (cgrid_context_create(NULL, &ctx) == CGRID_SUCCESS) {
    b_print_device(ctx);
    cgrid_context_destroy(&ctx);
  }
  double *v = malloc(6 * n * sizeof(double));
  double *cw = v, *ct = v + n, *cd = v + 2 * n, *ww = v + 3 * n, *wt = v + 4 * n, *wd = v + 5 * n;
  for (int i = 0; i < n; i++) {
    char dir[] = "/tmp/cgrid-coldstart-XXXXXX";
    if (!mkdtemp(dir)) {
      perror("bench_coldstart: mkdtemp");
      return 1;
    }
    run_times c, w;
    if (run_demo(cgrid, dir, &c) || run_demo(cgrid, dir, &w)) {
      fprintf(stderr, "bench_coldstart: '%s demo' failed (caches in %s)\n", cgrid, dir);
      return 1;
    }
    cw[i] = c.wall, ct[i] = c.table, cd[i] = c.deform;
    ww[i] = w.wall, wt[i] = w.table, wd[i] = w.deform;
    nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
  }
  double cold = b_median(cw, n), warm = b_median(ww, n);
  printf(
      "{\"bench\":\"coldstart\",\"command\":\"cgrid demo\",\"samples\":%d,"
      "\"cold_median_s\":%.3f,\"warm_median_s\":%.3f,\"first_minus_warm_s\":%.3f,"
      "\"target_s\":2,\"cold_table_build_s\":%.3f,\"cold_deform_s\":%.3f,"
      "\"warm_table_build_s\":%.3f,\"warm_deform_s\":%.3f}\n",
      n, cold, warm, cold - warm, b_median(ct, n), b_median(cd, n), b_median(wt, n),
      b_median(wd, n));
  free(v);
  return 0;
}
