/* cgrid: command-line front end. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static int cmd_help(int argc, char **argv);
static int cmd_version(int argc, char **argv);

/* Every command: name, arguments and summary for the top-level help, and
 * the handler (argv[0] is the command's name). One line per command. */
static const struct {
  const char *name, *args, *summary;
  int (*run)(int argc, char **argv);
} commands[] = {
    {"demo", "[NAME] [-o DIR] [--device D]", "run a built-in demo (default: naca0012)", cli_demo},
    {"check", "CASE [--dv FILE]", "validate a case, locate points, report", cli_check},
    {"build", "CASE", "build the sensitivity tables", cli_build},
    {"deform", "CASE --dv FILE -o DIR", "deform and write every geometry and grid", cli_deform},
    {"ffd", "PRM POINTS -o OUT", "apply a PyGeM FFD parameter file", cli_ffd},
    {"cache", "list|clear|warm", "the kernel and table caches on disk", cli_cache},
    {"jacobian", "CASE -o FILE", "dx/dD as .npy, .csv or sparse .coo", cli_jacobian},
    {"vjp", "CASE --seed FILE -o FILE", "dF/dD = J^T dF/dx for adjoint solvers", cli_vjp},
    {"fit", "CASE --target GEOM=FILE", "least-squares design vector for a target", cli_fit},
    {"serve", "CASE [--port N]", "the deformation service over HTTP", cli_serve},
    {"plot", "CASE [--dv FILE] -o FILE.png", "picture of the grids and geometries", cli_plot},
    {"info", "", "list the devices and the default", cli_info},
    {"version", "", "print the version", cmd_version},
    {"help", "", "this text", cmd_help},
};
#define NCOMMANDS (sizeof commands / sizeof commands[0])

static void usage(FILE *f) {
  fprintf(f, "usage: cgrid <command> [options]\n"
             "       cgrid                 (no command: the default demo, naca0012, into ./demo-out)\n"
             "\ncommands:\n");
  for (size_t i = 0; i < NCOMMANDS; i++) {
    char left[64];
    snprintf(left, sizeof left, "%s%s%s", commands[i].name, commands[i].args[0] ? " " : "",
             commands[i].args);
    fprintf(f, "  %-35s%s\n", left, commands[i].summary);
  }
  fprintf(f,
          "\n"
          "Each command takes --help. Device: --device or $CGRID_DEVICE (index, cpu, gpu,\n"
          "ref, or part of a device name). Exit codes: 0 ok, 1 failure (disk full,\n"
          "permission, device), 2 bad input. A command's output files appear together or\n"
          "not at all, and never replace one of its input files unless --in-place is\n"
          "given (docs/output-safety.md). Under mpirun (a build with MPI), build, deform,\n"
          "jacobian, vjp and fit spread every geometry over the ranks (docs/mpi.md).\n"
          "\n"
          "options for every command:\n"
          "  --max-nodes N        nodes of one control grid or FFD lattice (default 2^28)\n"
          "  --max-points N       points of one geometry or values of one array read\n"
          "                       (default 2^28); larger sizes fail at once as too large\n"
          "  --allow-unconverged  a smoothing solve short of its tolerance warns (with the\n"
          "                       residual reached) instead of failing with exit 2\n");
}

const char *cli_command = "demo";

const char *cli_target(const char *path) {
  static char buf[4096];
  const char *slash = strrchr(path, '/'), *base = slash ? slash + 1 : path;
  static const char prefix[] = ".cgrid-tmp."; /* docs/output-safety.md */
  if (strncmp(base, prefix, sizeof prefix - 1)) return path;
  const char *p = base + sizeof prefix - 1, *d = p;
  while (*d >= '0' && *d <= '9') d++;
  if (d == p || *d != '.') return path;
  snprintf(buf, sizeof buf, "%.*s%s", (int)(base - path), path, d + 1);
  return buf;
}

/* A device error without an origin ("unknown device 'x'", "backend 'x'
 * has no device") is the caller's own device string: in this program the
 * --device option (the case file's key and CGRID_DEVICE name themselves).
 * The message past its code name, or NULL for any other error. */
static const char *device_option_error(cgrid_status st) {
  if (st != CGRID_ERR_NO_DEVICE && st != CGRID_ERR_NO_OPENCL) return NULL;
  const char *m = cgrid_last_error(), *name = cgrid_status_name(st);
  size_t n = strlen(name);
  if (!strncmp(m, name, n) && !strncmp(m + n, ": ", 2)) m += n + 2;
  return !strncmp(m, "unknown device '", 16) || !strncmp(m, "backend '", 9) ? m : NULL;
}

int cli_fail(const char *cmd, const char *what, cgrid_status st) {
  const char *dev = device_option_error(st);
  if (dev)
    fprintf(stderr, "cgrid %s: --device: %s\n", cmd, dev);
  else if (what)
    fprintf(stderr, "cgrid %s: %s: %s\n", cmd, what, cgrid_last_error());
  else
    fprintf(stderr, "cgrid %s: %s\n", cmd, cgrid_last_error());
  return cgrid_status_is_bad_input(st) ? CLI_USAGE : CLI_FAIL;
}

int cli_write_dv(const char *path, cgrid_model m, const double *D, const char *comment) {
  int ndv = 0;
  cgrid_model_num_dvs(m, &ndv);
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  fprintf(f, "# %s\n", comment);
  for (int k = 0; k < ndv; k++) {
    const char *nm;
    cgrid_model_dv_name(m, k, &nm);
    fprintf(f, "%s %.17g\n", nm, D[k]);
  }
  int bad = ferror(f);
  bad |= fclose(f) != 0;
  return bad ? -1 : 0;
}

int cli_outset_new(const char *cmd, cgrid_case c, int in_place, cgrid_outset *os) {
  cgrid_status st = cgrid_outset_create(os);
  if (!st) st = cgrid_outset_allow_in_place(*os, in_place);
  int n = 0;
  const char *p;
  if (!st && c) st = cgrid_case_num_inputs(c, &n);
  for (int i = 0; i < n && !st; i++)
    if (!(st = cgrid_case_input(c, i, &p))) st = cgrid_outset_add_input(*os, p);
  if (!st) return CLI_OK;
  cgrid_outset_destroy(os);
  return cli_fail(cmd, NULL, st);
}

int cli_temp(const char *cmd, cgrid_outset os, const char *path, const char **tmp) {
  cgrid_status st = cgrid_outset_temp(os, path, tmp);
  return st ? cli_fail(cmd, path, st) : CLI_OK;
}

int cli_commit(const char *cmd, cgrid_outset *os, int list) {
  cgrid_status st = cgrid_outset_commit(*os);
  size_t n = 0;
  const char *p;
  if (!st && list && !cgrid_outset_num(*os, &n))
    for (size_t i = 0; i < n; i++)
      if (!cgrid_outset_path(*os, i, &p)) printf("  wrote %s\n", p);
  cgrid_outset_destroy(os);
  return st ? cli_fail(cmd, NULL, st) : CLI_OK;
}

/* What each option's value is, for "missing value" errors. */
static const char *opt_value_what(const char *name) {
  static const char *const what[][2] = {
      {"--dv", "a design-vector file"}, {"-o", "an output file or folder"},
      {"--output", "an output file or folder"}, {"--device", "a device: index, cpu, gpu, ref or a name"},
      {"--seed", "a seed file"}, {"--target", "GEOM=FILE"}, {"--geometry", "a geometry name"},
      {"--format", "a format name"}, {"--title", "a title"}, {"--port", "a port number"},
      {"--tikhonov", "a number"}, {"--rcond", "a number"}, {"--azimuth", "degrees"},
      {"--elevation", "degrees"}, {"--width", "pixels"}, {"--max-nodes", "a positive integer"},
      {"--max-points", "a positive integer"}};
  for (size_t k = 0; k < sizeof what / sizeof what[0]; k++)
    if (!strcmp(name, what[k][0])) return what[k][1];
  return "a value";
}

static int is_name(const char *arg, const char *name) {
  size_t n = strlen(name);
  return !strncmp(arg, name, n) && (arg[n] == '\0' || arg[n] == '=');
}

/* arg is the option name or "name=value" (-o and --output are one option). */
static int is_opt(const char *arg, const char *name) {
  if (!strcmp(name, "-o") || !strcmp(name, "--output"))
    return is_name(arg, "-o") || is_name(arg, "--output");
  return is_name(arg, name);
}

const char *cli_opt(int argc, char **argv, int *i, const char *name) {
  const char *arg = argv[*i];
  if (!is_name(arg, name)) return NULL;
  const char *eq = arg[strlen(name)] ? arg + strlen(name) : NULL;
  /* usage errors at parse time, before anything is open: exit at once */
  if (!eq && (*i + 1 >= argc || !strncmp(argv[*i + 1], "--", 2))) {
    fprintf(stderr, "cgrid %s: %s: missing value (%s)\n", argv[0], name, opt_value_what(name));
    exit(CLI_USAGE);
  }
  for (int j = 1; j < *i; j++)
    if (is_opt(argv[j], name)) {
      fprintf(stderr, "cgrid %s: %s given twice ('%s' and '%s'): give it once\n", argv[0], name,
              argv[j], arg);
      exit(CLI_USAGE);
    }
  return eq ? eq + 1 : argv[++*i];
}

/* cli_opt over the whole command line (argv[1] the command's name). */
static const char *cmd_opt(int argc, char **argv, int *i, const char *name) {
  int j = *i - 1;
  const char *v = cli_opt(argc - 1, argv + 1, &j, name);
  *i = j + 1;
  return v;
}

/* The options every command takes, taken out of argv (after the command
 * name) into the library's limits; 0, or the exit code of a bad value.
 * argv is compacted only after the scan, so that cli_opt sees every
 * earlier copy of an option given twice. */
static int global_opts(int *argc, char **argv) {
  cgrid_limits l;
  cgrid_limits_get(&l);
  int out = 2;
  char **kept = malloc((size_t)*argc * sizeof *kept);
  if (!kept) {
    fprintf(stderr, "cgrid: out of memory\n");
    return CLI_FAIL;
  }
  for (int i = 2; i < *argc; i++) {
    const char *v = NULL, *name = argv[i];
    uint64_t *dst = NULL;
    if (!strcmp(argv[i], "--allow-unconverged"))
      l.allow_unconverged = 1;
    else if ((v = cmd_opt(*argc, argv, &i, "--max-nodes")))
      dst = &l.max_nodes;
    else if ((v = cmd_opt(*argc, argv, &i, "--max-points")))
      dst = &l.max_points;
    else {
      kept[out++] = argv[i];
      continue;
    }
    if (dst) {
      char *end;
      unsigned long long n = strtoull(v, &end, 10);
      if (end == v || *end || !n || v[0] == '-' || n == ULLONG_MAX) {
        fprintf(stderr, "cgrid: %.40s: expected a positive integer, got '%s'\n", name, v);
        free(kept);
        return CLI_USAGE;
      }
      *dst = n;
    }
  }
  for (int i = 2; i < out; i++) argv[i] = kept[i];
  free(kept);
  *argc = out;
  argv[out] = NULL;
  cgrid_limits_set(&l);
  return 0;
}

static int cmd_help(int argc, char **argv) {
  (void)argc, (void)argv;
  usage(stdout);
  return CLI_OK;
}

static int cmd_version(int argc, char **argv) {
  (void)argc, (void)argv;
  printf("cgrid %s\n", cgrid_version());
  return CLI_OK;
}

int main(int argc, char **argv) {
  if (argc > 2) {
    int rc = global_opts(&argc, argv);
    if (rc) return rc;
  }
  cli_command = argc > 1 ? argv[1] : "demo";
#ifdef CGRID_HAVE_MPI
  if (cli_mpi_launched()) return cli_mpi_main(argc, argv); /* under mpirun: docs/mpi.md */
#endif
  const char *cmd = argc > 1 ? argv[1] : "demo"; /* the main job is the default */
  if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h")) cmd = "help";
  if (!strcmp(cmd, "--version")) cmd = "version";
  int sub_argc = argc > 1 ? argc - 1 : 1;
  char **sub_argv = argc > 1 ? argv + 1 : argv;
  for (size_t i = 0; i < NCOMMANDS; i++)
    if (!strcmp(cmd, commands[i].name)) return commands[i].run(sub_argc, sub_argv);
  fprintf(stderr, "cgrid: unknown command '%s'\n", cmd);
  usage(stderr);
  return CLI_USAGE;
}
