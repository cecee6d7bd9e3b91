/* cgrid: command-line front end. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

static void usage(FILE *f) {
  fprintf(f,
          "usage: cgrid <command> [options]\n"
          "\n"
          "commands:\n"
          "  demo [NAME] [-o DIR] [--device D]  run a built-in demo (default: naca0012)\n"
          "  check CASE                         validate a case, locate points, report\n"
          "  build CASE                         build the sensitivity tables\n"
          "  deform CASE --dv FILE -o DIR       deform and write every geometry and grid\n"
          "  ffd PRM POINTS -o OUT              apply a PyGeM FFD parameter file\n"
          "  cache list|clear                   the kernel and table caches on disk\n"
          "  jacobian CASE -o FILE              dx/dD as .npy, .csv or sparse .coo\n"
          "  vjp CASE --seed FILE -o FILE       dF/dD = J^T dF/dx for adjoint solvers\n"
          "  fit CASE --target GEOM=FILE        least-squares design vector for a target\n"
          "  serve CASE [--port N]              the deformation service over HTTP\n"
          "  info                               list OpenCL devices and the default\n"
          "  version                            print the version\n"
          "  help                               this text\n"
          "\n"
          "Each command takes --help. Device: --device or $CGRID_DEVICE (index, cpu, gpu,\n"
          "ref, or part of a device name). Exit codes: 0 ok, 1 failure, 2 bad input.\n");
}

int cli_fail(const char *cmd, const char *what, cgrid_status st) {
  if (what) fprintf(stderr, "cgrid %s: %s: %s\n", cmd, what, cgrid_last_error());
  else fprintf(stderr, "cgrid %s: %s\n", cmd, cgrid_last_error());
  switch (st) {
    case CGRID_ERR_INVALID_ARG:
    case CGRID_ERR_NOT_FINITE:
    case CGRID_ERR_NO_DEVICE:
    case CGRID_ERR_DEGENERATE:
    case CGRID_ERR_NO_POINTS:
    case CGRID_ERR_DUPLICATE:
    case CGRID_ERR_NOT_FOUND:
    case CGRID_ERR_IO:
    case CGRID_ERR_PARSE:
      return CLI_USAGE;
    default:
      return CLI_FAIL;
  }
}

int cli_write_dv(const char *path, cgrid_model m, const double *D, const char *comment) {
  int ndv = 0;
  cgrid_model_num_dvs(m, &ndv);
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  FILE *f = fopen(tmp, "w");
  if (!f) return -1;
  fprintf(f, "# %s\n", comment);
  for (int k = 0; k < ndv; k++) {
    const char *nm;
    cgrid_model_dv_name(m, k, &nm);
    fprintf(f, "%s %.17g\n", nm, D[k]);
  }
  int bad = ferror(f);
  bad |= fclose(f) != 0;
  if (bad || rename(tmp, path) != 0) {
    remove(tmp);
    return -1;
  }
  return 0;
}

const char *cli_opt(int argc, char **argv, int *i, const char *name) {
  size_t n = strlen(name);
  if (!strncmp(argv[*i], name, n)) {
    if (argv[*i][n] == '=') return argv[*i] + n + 1;
    if (argv[*i][n] == '\0' && *i + 1 < argc) return argv[++*i];
  }
  return NULL;
}

int main(int argc, char **argv) {
  const char *cmd = argc > 1 ? argv[1] : "demo"; /* the main job is the default */
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    usage(stdout);
    return CLI_OK;
  }
  if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
    printf("cgrid %s\n", cgrid_version());
    return CLI_OK;
  }
  int sub_argc = argc > 1 ? argc - 1 : 1;
  char **sub_argv = argc > 1 ? argv + 1 : argv;
  if (!strcmp(cmd, "info")) return cli_info(sub_argc, sub_argv);
  if (!strcmp(cmd, "demo")) return cli_demo(sub_argc, sub_argv);
  if (!strcmp(cmd, "check")) return cli_check(sub_argc, sub_argv);
  if (!strcmp(cmd, "build")) return cli_build(sub_argc, sub_argv);
  if (!strcmp(cmd, "deform")) return cli_deform(sub_argc, sub_argv);
  if (!strcmp(cmd, "ffd")) return cli_ffd(sub_argc, sub_argv);
  if (!strcmp(cmd, "cache")) return cli_cache(sub_argc, sub_argv);
  if (!strcmp(cmd, "jacobian")) return cli_jacobian(sub_argc, sub_argv);
  if (!strcmp(cmd, "vjp")) return cli_vjp(sub_argc, sub_argv);
  if (!strcmp(cmd, "fit")) return cli_fit(sub_argc, sub_argv);
  if (!strcmp(cmd, "serve")) return cli_serve(sub_argc, sub_argv);
  fprintf(stderr, "cgrid: unknown command '%s'\n", cmd);
  usage(stderr);
  return CLI_USAGE;
}
