/* The tables behind the extension points: every status code has a class
 * (the CLI's exit code), every weight rule's name parses in a case file
 * and is documented, every file format of the table is found by its name
 * and its extensions, round-trips where it reads and writes, and has a
 * fuzz target where it reads. */
#include <dirent.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "mesh_impl.h"
#include "model_impl.h"
#include "test_util.h"

static char dir[256];

static const char *tmp(const char *name) {
  static char p[512];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  return p;
}

/* The class of each code is a promise to callers (exit 2: fix the input;
 * exit 1: the environment or the library), so it is spelled out here. */
static void test_status_classes(void) {
  static const struct {
    cgrid_status s;
    int bad_input;
  } want[] = {
      {CGRID_SUCCESS, 0},        {CGRID_ERR_INVALID_ARG, 1},   {CGRID_ERR_OUT_OF_MEMORY, 0},
      {CGRID_ERR_OPENCL, 0},     {CGRID_ERR_NO_OPENCL, 0},     {CGRID_ERR_NO_DEVICE, 1},
      {CGRID_ERR_NO_FP64, 0},    {CGRID_ERR_BUILD, 0},         {CGRID_ERR_IO, 1},
      {CGRID_ERR_NOT_FINITE, 1}, {CGRID_ERR_NOT_CONVERGED, 1}, {CGRID_ERR_STATE, 0},
      {CGRID_ERR_DEGENERATE, 1}, {CGRID_ERR_NO_POINTS, 1},     {CGRID_ERR_DUPLICATE, 1},
      {CGRID_ERR_NOT_FOUND, 1},  {CGRID_ERR_PARSE, 1},         {CGRID_ERR_WRITE, 0},
  };
  T_CHECK(sizeof want / sizeof want[0] == CGRID_STATUS_COUNT,
          "the test lists %zu codes, CGRID_STATUS_LIST %d: give the new code its class here",
          sizeof want / sizeof want[0], (int)CGRID_STATUS_COUNT);
  for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
    T_CHECK(cgrid_status_is_bad_input(want[i].s) == want[i].bad_input, "%s: bad input %d, want %d",
            cgrid_status_name(want[i].s), cgrid_status_is_bad_input(want[i].s), want[i].bad_input);
  T_CHECK(!cgrid_status_is_bad_input((cgrid_status)-1), "a value below the list has no class");
  T_CHECK(!cgrid_status_is_bad_input(CGRID_STATUS_COUNT), "a value past the list has no class");
}

/* Every name of CGRID_WEIGHT_LIST in a case file's `weights:` gives its
 * rule; every name is in docs/case-file.md; a name outside it is refused
 * with the list of names. */
static void test_weight_names(void) {
  static const struct {
    const char *name;
    cgrid_weight w;
  } rules[] = {
#define WEIGHT_ROW(id, name, coords, doc) {name, CGRID_WEIGHT_##id},
      CGRID_WEIGHT_LIST(WEIGHT_ROW)
#undef WEIGHT_ROW
  };
  FILE *doc = fopen(CGRID_SOURCE_DIR "/docs/case-file.md", "r");
  T_CHECK(doc != NULL, "cannot read docs/case-file.md");
  char docs[1 << 16] = "", line[1024];
  while (doc && fgets(line, sizeof line, doc))
    if (strstr(line, "weights:")) strncat(docs, line, sizeof docs - strlen(docs) - 1);
  if (doc) fclose(doc);
  for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++) {
    FILE *f = fopen(tmp("w.yaml"), "w");
    fprintf(f,
            "geometries:\n  - {name: a, naca: \"0012\", points: 41}\n"
            "control_grids:\n  - name: box\n    dims: [6, 5]\n"
            "    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n    weights: %s\n"
            "    faces: {jmax: {type: design, even: 3, direction: [0, 1]}}\n",
            rules[i].name);
    fclose(f);
    cgrid_case c;
    T_OK(cgrid_case_load(tmp("w.yaml"), "ref", &c));
    cgrid_grid g;
    T_OK(cgrid_model_find_grid(cgrid_case_model(c), "box", &g));
    T_CHECK(g->weight == rules[i].w, "weights: %s gave rule %d, want %d", rules[i].name,
            (int)g->weight, (int)rules[i].w);
    cgrid_case_destroy(&c);
    char word[64];
    snprintf(word, sizeof word, " %s", rules[i].name);
    T_CHECK(strstr(docs, word) != NULL, "docs/case-file.md's weights: line lacks '%s': %s",
            rules[i].name, docs);
  }
  FILE *f = fopen(tmp("w.yaml"), "w");
  fprintf(f,
          "geometries:\n  - {name: a, naca: \"0012\", points: 41}\n"
          "control_grids:\n  - name: box\n    dims: [6, 5]\n"
          "    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n    weights: cubic\n");
  fclose(f);
  cgrid_case c = NULL;
  T_FAILS(cgrid_case_load(tmp("w.yaml"), "ref", &c), CGRID_ERR_PARSE,
          "w.yaml:7: control_grids[0].weights");
  T_CHECK(strstr(cgrid_last_error(), "average, fd, idw") != NULL, "no list of names: %s",
          cgrid_last_error());
  cgrid_case_destroy(&c);
}

/* The fuzz targets of fuzz/targets.txt, blank-separated. */
static void fuzz_targets(char *out, size_t size) {
  FILE *f = fopen(CGRID_SOURCE_DIR "/fuzz/targets.txt", "r");
  T_CHECK(f != NULL, "cannot read fuzz/targets.txt");
  char line[128];
  out[0] = '\0';
  while (f && fgets(line, sizeof line, f)) {
    line[strcspn(line, "\r\n")] = '\0';
    if (line[0] && line[0] != '#') snprintf(out + strlen(out), size - strlen(out), " %s ", line);
  }
  if (f) fclose(f);
}

/* Sorted file names of fuzz/seeds/<target>/, blank-separated. */
static int seeds(const char *target, char names[][256], int max) {
  char d[512];
  snprintf(d, sizeof d, "%s/fuzz/seeds/%s", CGRID_SOURCE_DIR, target);
  DIR *dp = opendir(d);
  int n = 0;
  for (struct dirent *e; dp && (e = readdir(dp)) && n < max;)
    if (e->d_name[0] != '.') snprintf(names[n++], 256, "%s/%s", d, e->d_name);
  if (dp) closedir(dp);
  for (int i = 1; i < n; i++) /* insertion sort: a handful */
    for (int j = i; j > 0 && strcmp(names[j - 1], names[j]) > 0; j--) {
      char t[256];
      memcpy(t, names[j], 256);
      memcpy(names[j], names[j - 1], 256);
      memcpy(names[j - 1], t, 256);
    }
  return n;
}

static void copy_file(const char *from, const char *to) {
  FILE *a = fopen(from, "rb"), *b = fopen(to, "wb");
  char buf[4096];
  for (size_t k; a && b && (k = fread(buf, 1, sizeof buf, a)) > 0;) fwrite(buf, 1, k, b);
  if (a) fclose(a);
  if (b) fclose(b);
}

/* A readable and writable format: the first of its fuzz seeds that reads
 * is written under the format's first extension (else its name), read back
 * by detection, and must give the same format and the same coordinates,
 * bit for bit; a format with a probe must be found by it under an unknown
 * extension. */
static void roundtrip(cgrid_format id, const cgrid_format_ops *f) {
  char names[16][256];
  int n = seeds(f->name, names, 16);
  cgrid_mesh m = NULL;
  for (int i = 0; i < n && !m; i++)
    if (cgrid_mesh_read(names[i], id, 0, &m)) m = NULL;
  T_CHECK(m != NULL, "format %s: none of the %d seeds in fuzz/seeds/%s reads", f->name, n, f->name);
  if (!m) return;
  char ext[32], out[64];
  snprintf(ext, sizeof ext, "%.*s", (int)strcspn(f->extensions, " "), f->extensions);
  snprintf(out, sizeof out, "rt.%s", ext[0] ? ext : f->name);
  T_OK(cgrid_mesh_write(m, NULL, tmp(out)));
  T_CHECK(cgrid_format_detect(tmp(out)) == m->format, "format %s: %s is detected as %d, want %d",
          f->name, out, (int)cgrid_format_detect(tmp(out)), (int)m->format);
  cgrid_mesh b;
  T_OK(cgrid_mesh_read(tmp(out), CGRID_FMT_AUTO, 0, &b));
  T_CHECK(b->format == m->format && b->npts == m->npts && b->dim == m->dim,
          "format %s: read back as format %d, %zu points of dim %d; want %d, %zu, %d", f->name,
          (int)b->format, b->npts, b->dim, (int)m->format, m->npts, m->dim);
  if (b->npts == m->npts && b->dim == m->dim)
    T_CHECK(!memcmp(b->x, m->x, m->npts * m->dim * sizeof(double)),
            "format %s: coordinates differ after a round trip (exact)", f->name);
  cgrid_mesh_destroy(&b);
  if (f->probe) {
    char from[512];
    snprintf(from, sizeof from, "%s", tmp(out));
    copy_file(from, tmp("probe.bin"));
    T_CHECK(cgrid_format_detect(tmp("probe.bin")) == id, "format %s: its probe misses %s", f->name,
            out);
  }
  cgrid_mesh_destroy(&m);
}

/* Every entry of the format table: its names and extensions select it, it
 * round-trips (readers and writers) or its output is refused as input
 * (write only), and every reader has a fuzz target. */
static void test_formats(void) {
  char targets[1024];
  fuzz_targets(targets, sizeof targets);
  int nformats = 0;
  for (int id = 1; id < cgrid_format_end(); id++) {
    const cgrid_format_ops *f = cgrid_format_get(id);
    T_CHECK(f != NULL, "format %d has no entry in host/io/formats.c", id);
    if (!f) continue;
    nformats++;
    T_CHECK((int)cgrid_format_from_name(f->name) == id, "name '%s' selects %d, not %d", f->name,
            (int)cgrid_format_from_name(f->name), id);
    char w[64];
    for (const char *l = f->aliases; *l; l += strspn(l, " ")) {
      snprintf(w, sizeof w, "%.*s", (int)strcspn(l, " "), l);
      l += strlen(w);
      T_CHECK((int)cgrid_format_from_name(w) == id, "alias '%s' of %s selects %d", w, f->name,
              (int)cgrid_format_from_name(w));
    }
    for (const char *l = f->extensions; *l; l += strspn(l, " ")) {
      snprintf(w, sizeof w, "%.*s", (int)strcspn(l, " "), l);
      l += strlen(w);
      T_CHECK((int)cgrid_format_from_extension(w) == id, "extension .%s of %s selects %d", w,
              f->name, (int)cgrid_format_from_extension(w));
    }
    T_CHECK(f->read || f->write || f->write_file, "format %s neither reads nor writes", f->name);
    T_CHECK(!(f->write && f->write_file), "format %s has two writers", f->name);
    if (f->read) { /* a fuzz target reads with it: its own, or one of the same reader */
      int fuzzed = 0;
      for (int k = 1; k < cgrid_format_end(); k++) {
        const cgrid_format_ops *o = cgrid_format_get(k);
        char word[80];
        snprintf(word, sizeof word, " %s ", o ? o->name : "");
        fuzzed |= o && o->read == f->read && strstr(targets, word) != NULL;
      }
      T_CHECK(fuzzed, "format %s: no fuzz target in fuzz/targets.txt reads with it", f->name);
    }
    if (f->read && (f->write || f->write_file) && strstr(targets, f->name)) roundtrip(id, f);
  }
  T_CHECK(nformats >= 9, "only %d formats in the table", nformats);
  /* docs/case-file.md's `format:` comment names every format that reads */
  FILE *doc = fopen(CGRID_SOURCE_DIR "/docs/case-file.md", "r");
  char docs[4096] = "", line[1024];
  int in = 0;
  while (doc && fgets(line, sizeof line, doc)) {
    in = strstr(line, "format: npy") ? 1 : in && strstr(line, "   # ") ? in : 0;
    if (in) strncat(docs, line, sizeof docs - strlen(docs) - 1);
  }
  if (doc) fclose(doc);
  for (int id = 1; id < cgrid_format_end(); id++) {
    const cgrid_format_ops *f = cgrid_format_get(id);
    char word[80];
    snprintf(word, sizeof word, " %s", f ? f->name : "");
    T_CHECK(!f || !f->read || strstr(docs, word), "docs/case-file.md's format: lacks %s: %s",
            f ? f->name : "", docs);
  }
  /* a plain column file is no probe's: points */
  FILE *p = fopen(tmp("cols.bin"), "w");
  fprintf(p, "0 0\n1 0.5\n");
  fclose(p);
  T_CHECK(cgrid_format_detect(tmp("cols.bin")) == CGRID_FMT_POINTS, "a column file probed as %d",
          (int)cgrid_format_detect(tmp("cols.bin")));
  /* a case file names a format that reads: an output-only one is refused at its key */
  p = fopen(tmp("f.yaml"), "w");
  fprintf(p, "geometries:\n  - name: a\n    file: w.vtu\n    format: vtk\n");
  fclose(p);
  cgrid_case c = NULL;
  T_FAILS(cgrid_case_load(tmp("f.yaml"), "ref", &c), CGRID_ERR_PARSE,
          "f.yaml:4: geometries[0].format: expected auto, points, airfoil, plot3d, stl, su2, "
          "su2_surface, cgns or npy, got 'vtk'");
  cgrid_case_destroy(&c);
  /* write only: VTK from an SU2 mesh, refused as input */
  cgrid_mesh m, v = NULL;
  T_OK(cgrid_mesh_read(CGRID_SOURCE_DIR "/fuzz/seeds/su2/tri.su2", CGRID_FMT_SU2, 0, &m));
  T_OK(cgrid_mesh_write_as(m, NULL, CGRID_FMT_VTK, -1, tmp("w.vtu")));
  T_FAILS(cgrid_mesh_read(tmp("w.vtu"), CGRID_FMT_AUTO, 0, &v), CGRID_ERR_INVALID_ARG,
          "w.vtu: cannot read this format (vtk is output only)");
  cgrid_mesh_destroy(&m);
  /* the fuzz targets that are not formats are the three other parsers */
  for (const char *t = targets + strspn(targets, " "); *t; t += strspn(t, " ")) {
    char w[64];
    snprintf(w, sizeof w, "%.*s", (int)strcspn(t, " "), t);
    t += strlen(w);
    T_CHECK(cgrid_format_from_name(w) != CGRID_FMT_AUTO || !strcmp(w, "yaml") || !strcmp(w, "dv") ||
                !strcmp(w, "prm"),
            "fuzz target '%s' is no format name nor yaml, dv, prm", w);
  }
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-test-tables-%d", (int)getpid());
  T_OK(cgrid_make_folder(dir));
  test_status_classes();
  test_weight_names();
  test_formats();
  if (!t_failures) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) fprintf(stderr, "could not remove %s\n", dir);
  }
  return t_failures ? 1 : 0;
}
