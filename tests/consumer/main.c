/* A program built against an installed cgrid. */
#include <cgrid.h>
#include <stdio.h>
#include <string.h>

int main(void) {
  cgrid_context ctx;
  if (cgrid_context_create("ref", &ctx) != CGRID_SUCCESS) {
    fprintf(stderr, "%s\n", cgrid_last_error());
    return 1;
  }
  int ok = strcmp(cgrid_context_backend(ctx), "ref") == 0 && strlen(cgrid_version()) > 0;
  cgrid_context_destroy(&ctx);
  return ok ? 0 : 1;
}
