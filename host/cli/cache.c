/* cgrid cache list|clear|warm: the kernel-binary and table caches on disk. */
#include <dirent.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

static int walk(int kind, int clear, size_t *count, double *bytes) {
  char dir[4096];
  if (cgrid_cache_folder(kind, dir, sizeof dir) != CGRID_SUCCESS) {
    fprintf(stderr, "cgrid cache: %s\n", cgrid_last_error());
    return CLI_FAIL;
  }
  const char *ext = kind ? ".tbl" : ".clbin";
  DIR *d = opendir(dir);
  if (!d) return CLI_OK;
  printf("%s cache: %s\n", kind ? "table" : "kernel", dir);
  struct dirent *e;
  while ((e = readdir(d))) {
    if (!strstr(e->d_name, ext)) continue; /* also stale .tmp files of killed writers */
    char p[4400];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    if (stat(p, &st) != 0 || !S_ISREG(st.st_mode)) continue;
    (*count)++;
    *bytes += st.st_size;
    if (clear) {
      if (unlink(p) != 0) fprintf(stderr, "cgrid cache: cannot remove %s\n", p);
    } else {
      char when[32];
      strftime(when, sizeof when, "%Y-%m-%d %H:%M", localtime(&st.st_mtime));
      printf("  %10lld  %s  %s\n", (long long)st.st_size, when, e->d_name);
    }
  }
  closedir(d);
  return CLI_OK;
}

int cli_cache(int argc, char **argv) {
  const char *what = argc > 1 ? argv[1] : "";
  if (!strcmp(what, "--help") || !strcmp(what, "-h") || !*what) {
    printf(
        "usage: cgrid cache list|clear|warm [--device D]\n\n"
        "list, clear: the entries (size, last use, name) of the kernel-binary cache and\n"
        "the table cache ($XDG_CACHE_HOME/cgrid, ~/.cache/cgrid; tables also\n"
        "$CGRID_TABLE_CACHE_DIR), or remove them.\n"
        "warm: build every kernel program of device D (default: the default device)\n"
        "and write it to the kernel-binary cache, then run small models on it so that\n"
        "the driver compiles what their launches need (PoCL keeps that in its own\n"
        "cache, $POCL_CACHE_DIR): later runs compile nothing. Runs build only the\n"
        "programs they use, when first used; on PoCL, whose own cache keeps what a\n"
        "run compiled, only warm writes entries here. `make build` runs it.\n");
    return *what ? CLI_OK : CLI_USAGE;
  }
  if (!strcmp(what, "warm")) return cli_cache_warm(argc, argv);
  int clear = !strcmp(what, "clear");
  if (!clear && strcmp(what, "list")) {
    fprintf(stderr, "cgrid cache: expected 'list', 'clear' or 'warm', got '%s'\n", what);
    return CLI_USAGE;
  }
  size_t n = 0;
  double bytes = 0;
  for (int kind = 0; kind < 2; kind++)
    if (walk(kind, clear, &n, &bytes)) return CLI_FAIL;
  printf("%s %zu entries, %.1f MiB\n", clear ? "removed" : "total", n, bytes / 1048576.0);
  return CLI_OK;
}
