/* cgrid info: every device, what it can do, and the default. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* A device string the driver gave: "?" is what the device layer stores for
 * one it could not read (a driver's string longer than the field). */
static int known(const char *s) { return s[0] && strcmp(s, "?"); }

int cli_info(int argc, char **argv) {
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf(
          "usage: cgrid info\n\nLists every device (index, name, type, platform,\n"
          "driver and OpenCL version (left out when the driver does not give it),\n"
          "compute units, memory, fp64) and marks the default. The plain C\n"
          "reference path 'ref' is always available.\n");
      return CLI_OK;
    }
    fprintf(stderr, "cgrid info: unknown option '%s'\n", argv[i]);
    return CLI_USAGE;
  }
  printf("cgrid %s\n", cgrid_version());
  int n = cgrid_device_count(), def = -1;
  cgrid_device_info none;
  if (n == 0 && cgrid_device_get_info(0, &none)) /* its error says why there is none */
    printf("devices: unavailable: %s\n", cgrid_last_error());
  for (int i = 0; i < n; i++) {
    cgrid_device_info d;
    if (cgrid_device_get_info(i, &d)) continue;
    if (d.is_default) def = i;
    printf("[%d]%s %s\n", i, d.is_default ? " (default)" : "", d.name);
    printf("     type %s, platform %s, vendor %s\n", d.type, d.platform, d.vendor);
    if (known(d.driver) || known(d.version)) /* the OpenCL version only when known */
      printf("     driver %s%s%s\n", known(d.driver) ? d.driver : "unknown",
             known(d.version) ? ", " : "", known(d.version) ? d.version : "");
    printf("     compute units %u, global memory %.1f GiB (max allocation %.1f GiB), fp64 %s\n",
           d.compute_units, d.global_mem / 1073741824.0, d.max_alloc / 1073741824.0,
           d.fp64 ? "yes" : "NO (cannot run cgrid's float64 kernels)");
  }
  printf("[ref]%s plain C reference path (always available)\n", def < 0 ? " (default)" : "");
  const char *env = getenv("CGRID_DEVICE");
  if (env && *env) {
    cgrid_context ctx;
    cgrid_status st = cgrid_context_create(NULL, &ctx);
    if (st) return cli_fail("info", "CGRID_DEVICE", st);
    printf("CGRID_DEVICE=%s selects: %s\n", env, cgrid_context_device_name(ctx));
    cgrid_context_destroy(&ctx);
  }
  return CLI_OK;
}
