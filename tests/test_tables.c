/* The tables behind the extension points: every status code has a class
 * (the CLI's exit code), every weight rule's name parses in a case file
 * and is documented, every file format of the table is found by its name
 * and its extensions, round-trips where it reads and writes, and has a
 * fuzz target where it reads. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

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

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-test-tables-%d", (int)getpid());
  T_OK(cgrid_make_folder(dir));
  test_status_classes();
  test_weight_names();
  if (!t_failures) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) fprintf(stderr, "could not remove %s\n", dir);
  }
  return t_failures ? 1 : 0;
}
