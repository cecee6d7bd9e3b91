/* The worked example of docs/contributing.md, compiled: the OBJ format of
 * docs/examples/format_obj.c added to the format table, then a file
 * written and read back with it (found by extension and by its probe),
 * its errors, a clash refused; and the guide quotes the file as it is. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "mesh_impl.h"
#include "test_util.h"

extern const cgrid_format_ops cgrid_format_obj;

static char dir[256];
static const char *tmp(const char *name) {
  static char p[512];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  return p;
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  static char buf[3][1 << 16];
  static int k;
  char *b = buf[k++ % 3];
  size_t n = fread(b, 1, sizeof buf[0] - 1, f);
  b[n] = '\0';
  fclose(f);
  return b;
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-test-format-example-%d", (int)getpid());
  T_OK(cgrid_make_folder(dir));
  cgrid_format obj;
  T_OK(cgrid_format_add(&cgrid_format_obj, &obj));
  T_CHECK(cgrid_format_from_name("obj") == obj && cgrid_format_from_name("wavefront") == obj,
          "obj is not found by its names");
  cgrid_format again;
  T_FAILS(cgrid_format_add(&cgrid_format_obj, &again), CGRID_ERR_DUPLICATE, "format 'obj'");

  /* an airfoil out as OBJ, back by extension: the same points, bit for bit */
  cgrid_mesh m, b;
  T_OK(cgrid_mesh_read(CGRID_DATA_DIR "/naca0012.dat", CGRID_FMT_AUTO, 0, &m));
  T_OK(cgrid_mesh_write_as(m, NULL, obj, -1, tmp("naca.obj")));
  T_OK(cgrid_mesh_read(tmp("naca.obj"), CGRID_FMT_AUTO, 0, &b));
  T_CHECK(b->format == obj, "read back as format %d, not obj (%d)", (int)b->format, (int)obj);
  T_CHECK(b->npts == m->npts && b->dim == m->dim, "%zu points of dim %d, want %zu of %d", b->npts,
          b->dim, m->npts, m->dim);
  if (b->npts == m->npts && b->dim == m->dim)
    T_CHECK(!memcmp(b->x, m->x, m->npts * m->dim * sizeof(double)), "coordinates differ (exact)");
  /* written back in its own format by cgrid_mesh_write */
  T_OK(cgrid_mesh_write(b, NULL, tmp("again.obj")));
  char *one = slurp(tmp("naca.obj")), *two = slurp(tmp("again.obj"));
  T_CHECK(one && two && !strcmp(one, two), "an OBJ file written back differs");
  cgrid_mesh_destroy(&b);
  cgrid_mesh_destroy(&m);

  /* without the extension: the probe */
  FILE *f = fopen(tmp("cube.txt.bak"), "w");
  fprintf(f, "# a cube's corner\nv 0 0 0\nv 1 0 0\nvn 0 0 1\nv 1 1 0.5\nf 1 2 3\n");
  fclose(f);
  T_CHECK(cgrid_format_detect(tmp("cube.txt.bak")) == obj, "the probe misses an OBJ file: %d",
          (int)cgrid_format_detect(tmp("cube.txt.bak")));
  T_OK(cgrid_mesh_read(tmp("cube.txt.bak"), CGRID_FMT_AUTO, 0, &b));
  T_CHECK(b->npts == 3 && b->dim == 3 && b->x[8] == 0.5, "cube: %zu points of dim %d", b->npts,
          b->dim);
  cgrid_mesh_destroy(&b);

  /* bad input names the file and the line */
  f = fopen(tmp("bad.obj"), "w");
  fprintf(f, "v 0 0 0\nv 1 zero 0\n");
  fclose(f);
  T_FAILS(cgrid_mesh_read(tmp("bad.obj"), CGRID_FMT_AUTO, 0, &b), CGRID_ERR_PARSE,
          "bad.obj:2: expected 'v x y [z]' like the first vertex, got 'v 1 zero 0'");

  /* docs/contributing.md quotes the example as it is */
  char *doc = slurp(CGRID_SOURCE_DIR "/docs/contributing.md");
  char *src = slurp(CGRID_SOURCE_DIR "/docs/examples/format_obj.c");
  const char *open = doc ? strstr(doc, "<!-- quote: docs/examples/format_obj.c -->\n```c\n") : NULL;
  T_CHECK(open && src, "docs/contributing.md has no quote of docs/examples/format_obj.c");
  if (open && src) {
    open = strchr(strchr(open, '\n') + 1, '\n') + 1;
    T_CHECK(!strncmp(open, src, strlen(src)) && !strncmp(open + strlen(src), "```", 3),
            "docs/contributing.md's quote of docs/examples/format_obj.c is not the file");
  }
  if (!t_failures) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) fprintf(stderr, "could not remove %s\n", dir);
  }
  return t_failures ? 1 : 0;
}
