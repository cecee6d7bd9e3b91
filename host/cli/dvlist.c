/* The design-variable names that `cgrid check` lists. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* A name's group: up to its second dot ("box.jmin" of "box.jmin.3", "lat.0"
 * of the FFD name "lat.0.1.2.x"), or to its first dot for two parts. */
static size_t stem(const char *nm) {
  const char *d = strchr(nm, '.');
  if (!d) return strlen(nm);
  const char *e = strchr(d + 1, '.');
  return (size_t)((e ? e : d) - nm);
}

static const char *dv_name(cgrid_model m, int k) {
  const char *nm = NULL;
  return cgrid_model_dv_name(m, k, &nm) == CGRID_SUCCESS && nm ? nm : "?";
}

/* The index after the stem, or -1 when the rest is no plain number. */
static long suffix(const char *nm, size_t s) {
  char *end;
  if (nm[s] != '.' || nm[s + 1] < '0' || nm[s + 1] > '9') return -1;
  long v = strtol(nm + s + 1, &end, 10);
  return *end ? -1 : v;
}

/* "box.jmin.{0, 2..29} (29)" when every name is the stem and a number,
 * else "first .. last (count)". */
static void print_long(FILE *out, cgrid_model m, int k0, int k1, size_t s) {
  int numeric = 1;
  for (int k = k0; k < k1 && numeric; k++) numeric = suffix(dv_name(m, k), s) >= 0;
  if (!numeric) {
    fprintf(out, "    %s .. %s (%d)\n", dv_name(m, k0), dv_name(m, k1 - 1), k1 - k0);
    return;
  }
  fprintf(out, "    %.*s.{", (int)s, dv_name(m, k0));
  for (int k = k0, r; k < k1; k = r) {
    long lo = suffix(dv_name(m, k), s);
    for (r = k + 1; r < k1 && suffix(dv_name(m, r), s) == lo + (r - k);) r++;
    fprintf(out, r - k > 1 ? "%s%ld..%ld" : "%s%ld", k > k0 ? ", " : "", lo, lo + (r - k - 1));
  }
  fprintf(out, "} (%d)\n", k1 - k0);
}

void cli_print_dv_names(FILE *out, cgrid_model m, int width) {
  int ndv = 0;
  cgrid_model_num_dvs(m, &ndv);
  if (ndv <= 0) return;
  fprintf(out, "  design variables:\n");
  for (int k0 = 0, k1; k0 < ndv; k0 = k1) {
    const char *first = dv_name(m, k0);
    size_t s = stem(first);
    for (k1 = k0 + 1; k1 < ndv; k1++) {
      const char *nm = dv_name(m, k1);
      if (stem(nm) != s || strncmp(nm, first, s)) break;
    }
    if (k1 - k0 > CLI_DV_GROUP_MAX) {
      print_long(out, m, k0, k1, s);
      continue;
    }
    int col = fprintf(out, "   ");
    for (int k = k0; k < k1; k++) {
      const char *nm = dv_name(m, k);
      int len = (int)strlen(nm);
      if (k > k0 && col + 1 + len > width) {
        fputc('\n', out);
        col = fprintf(out, "     ");
      }
      col += fprintf(out, " %s", nm);
    }
    fputc('\n', out);
  }
}
