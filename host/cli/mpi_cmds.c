/* cgrid under mpirun: build, deform, jacobian, vjp and fit with every
 * geometry's points spread over the ranks (docs/mpi.md). Rank 0 prints;
 * each rank writes its own files. After every phase the ranks agree on
 * the outcome (the library's collective calls agree inside; this file's
 * own steps through cli_agree), so a rank that fails makes every rank
 * exit with its exit code, and none waits for it. */
#ifdef CGRID_HAVE_MPI
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cgrid_mpi.h"
#include "cli.h"

static int g_rank, g_size;

int cli_mpi_launched(void) {
  return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_RANK");
}

/* the largest exit code of any rank, on every rank */
static int cli_agree(int rc) {
  MPI_Allreduce(MPI_IN_PLACE, &rc, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return rc;
}

typedef struct {
  const char *cmd, *case_path, *device, *dv, *out, *geometry, *seed, *target;
  double tikhonov, rcond;
} margs;

static const char *usage_text =
    "usage: mpirun -n N cgrid build|deform|jacobian|vjp|fit CASE [options]\n\n"
    "Under mpirun every geometry's points are spread over the ranks (the case's\n"
    "'partition:' key; a block of each geometry by default). Options:\n"
    "  --device D         this rank's device; %l: the node-local rank, %r: the rank\n"
    "                     (a number is taken modulo the device count), e.g. %l\n"
    "  deform:   --dv FILE -o DIR  (each rank writes NAME.RANK.EXT; a block as .npy)\n"
    "  jacobian: -o FILE.npy [--geometry G]  (this rank's rows, to FILE.RANK.npy or\n"
    "                     to FILE with %d replaced by the rank)\n"
    "  vjp:      --seed FILE -o FILE [--geometry G]  (the seed of all points, or one\n"
    "                     file per rank with %d; rank 0 writes dF/dD)\n"
    "  fit:      --target GEOM=FILE -o FILE [--tikhonov L] [--rcond R]  (TSQR)\n"
    "Rank 0 prints. A rank that fails makes every rank exit with its code.\n";

static int parse(int argc, char **argv, margs *a) {
  const char *v;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fputs(usage_text, stdout);
      return -1;
    }
    if ((v = cli_opt(argc, argv, &i, "--device")))
      a->device = v;
    else if ((v = cli_opt(argc, argv, &i, "--dv")))
      a->dv = v;
    else if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output")))
      a->out = v;
    else if ((v = cli_opt(argc, argv, &i, "--geometry")))
      a->geometry = v;
    else if ((v = cli_opt(argc, argv, &i, "--seed")))
      a->seed = v;
    else if ((v = cli_opt(argc, argv, &i, "--target")))
      a->target = v;
    else if ((v = cli_opt(argc, argv, &i, "--tikhonov")))
      a->tikhonov = atof(v);
    else if ((v = cli_opt(argc, argv, &i, "--rcond")))
      a->rcond = atof(v);
    else if (argv[i][0] == '-' || a->case_path) {
      fprintf(stderr, "cgrid %s: unexpected argument '%s' (see cgrid %s --help)\n", a->cmd, argv[i],
              a->cmd);
      return CLI_USAGE;
    } else
      a->case_path = argv[i];
  }
  if (!a->case_path) {
    fprintf(stderr, "cgrid %s: missing CASE file\n", a->cmd);
    return CLI_USAGE;
  }
  return 0;
}

/* path with %d replaced by the rank, else (several ranks) ".RANK" before
 * the extension; keep: the path as it is when it has no %d */
static void rank_path(const char *path, int keep, char *out, size_t n) {
  const char *pc = strstr(path, "%d"), *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
  if (pc)
    snprintf(out, n, "%.*s%d%s", (int)(pc - path), path, g_rank, pc + 2);
  else if (keep || g_size == 1)
    snprintf(out, n, "%s", path);
  else if (dot && (!slash || dot > slash))
    snprintf(out, n, "%.*s.%d%s", (int)(dot - path), path, g_rank, dot);
  else
    snprintf(out, n, "%s.%d", path, g_rank);
}

static int pick_geometry(const margs *a, cgrid_model m, cgrid_geometry *geom) {
  int ng;
  cgrid_model_num_geometries(m, &ng);
  cgrid_status st = CGRID_SUCCESS;
  if (a->geometry)
    st = cgrid_model_find_geometry(m, a->geometry, geom);
  else if (ng == 1)
    st = cgrid_model_geometry_at(m, 0, geom);
  else {
    fprintf(stderr, "cgrid %s: the case has %d geometries; pick one with --geometry NAME\n", a->cmd,
            ng);
    return CLI_USAGE;
  }
  return st ? cli_fail(a->cmd, NULL, st) : CLI_OK;
}

/* This rank's rows of a points file (npts x dim) for geom: a file per rank
 * (%d in the name), or the whole geometry's, cut to this rank's block. */
static int read_rows(const margs *a, cgrid_case c, cgrid_geometry geom, const char *file,
                     double **rows) {
  cgrid_geometry_info in;
  cgrid_geometry_get_info(geom, &in);
  int64_t first;
  size_t total;
  cgrid_status st = cgrid_case_partition(c, geom, &first, &total); /* collective */
  if (st) return cli_fail(a->cmd, NULL, st);
  char path[4200];
  int per_rank = strstr(file, "%d") != NULL;
  rank_path(file, 1, path, sizeof path);
  if (!per_rank && first < 0) {
    fprintf(stderr,
            "cgrid %s: %s: geometry '%s' has a file per rank: give one %s per rank "
            "with %%d in its name\n",
            a->cmd, file, in.name, a->seed ? "seed" : "target");
    return CLI_USAGE;
  }
  cgrid_mesh mesh;
  if ((st = cgrid_mesh_read(path, CGRID_FMT_POINTS, in.dim, &mesh)))
    return cli_fail(a->cmd, path, st);
  cgrid_mesh_info mi;
  const double *x;
  cgrid_mesh_get_info(mesh, &mi);
  cgrid_mesh_coords(mesh, &x);
  size_t want = per_rank ? in.npts : total, off = per_rank ? 0 : (size_t)first;
  int rc = CLI_OK;
  if (mi.npts != want || mi.dim != in.dim) {
    fprintf(stderr,
            "cgrid %s: rank %d: %s has %zu rows of %d values; geometry '%s' needs %zu of %d\n",
            a->cmd, g_rank, path, mi.npts, mi.dim, in.name, want, in.dim);
    rc = CLI_USAGE;
  } else if (!(*rows = calloc(in.npts * in.dim + 1, sizeof(double))))
    rc = CLI_FAIL;
  else
    memcpy(*rows, x + off * in.dim, in.npts * in.dim * sizeof(double));
  cgrid_mesh_destroy(&mesh);
  return rc;
}

static int do_deform(const margs *a, cgrid_case c, cgrid_model m, int ndv) {
  if (!a->dv || !a->out) {
    fprintf(stderr, "cgrid deform: needs --dv FILE and -o DIR\n");
    return CLI_USAGE;
  }
  double *D = calloc(ndv + 1, sizeof(double));
  cgrid_status st = D ? cgrid_model_read_dv(m, a->dv, D, ndv) : CGRID_ERR_OUT_OF_MEMORY;
  int rc = cli_agree(st ? cli_fail("deform", a->dv, st) : CLI_OK);
  if (!rc && (st = cgrid_model_deform(m, D, ndv))) rc = cli_fail("deform", NULL, st);
  if (!rc && (st = cgrid_case_write_outputs(c, a->out, NULL, NULL)))
    rc = cli_fail("deform", a->out, st);
  rc = cli_agree(rc);
  if (!rc) printf("deformed over %d ranks: files per rank in %s\n", g_size, a->out);
  free(D);
  return rc;
}

static int do_jacobian(const margs *a, cgrid_model m, cgrid_geometry geom, int ndv) {
  if (!a->out) {
    fprintf(stderr, "cgrid jacobian: needs -o FILE.npy\n");
    return CLI_USAGE;
  }
  cgrid_geometry_info in;
  cgrid_geometry_get_info(geom, &in);
  size_t rows = in.npts * in.dim, n = rows * (size_t)ndv;
  double *J = calloc(n + 1, sizeof(double));
  char path[4200];
  rank_path(a->out, 0, path, sizeof path);
  cgrid_status st = J ? cgrid_model_jacobian(m, geom, J, n) : CGRID_ERR_OUT_OF_MEMORY;
  if (!st) st = cgrid_write_npy(path, rows, (size_t)ndv, J);
  int rc = cli_agree(st ? cli_fail("jacobian", path, st) : CLI_OK);
  uint64_t all = rows;
  MPI_Allreduce(MPI_IN_PLACE, &all, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  if (!rc)
    printf(
        "jacobian of %s: %llu x %d over %d ranks, each rank's rows in its own file (%s on rank "
        "0)\n",
        in.name, (unsigned long long)all, ndv, g_size, path);
  free(J);
  return rc;
}

static int write_dv_rank0(const char *cmd, const char *out, cgrid_model m, const double *D,
                          const char *comment) {
  int rc = CLI_OK;
  if (g_rank == 0 && cli_write_dv(out, m, D, comment)) {
    fprintf(stderr, "cgrid %s: cannot write %s: %s\n", cmd, out, strerror(errno));
    rc = CLI_FAIL;
  }
  return cli_agree(rc);
}

static int do_vjp(const margs *a, cgrid_case c, cgrid_model m, cgrid_geometry geom, int ndv) {
  if (!a->seed || !a->out) {
    fprintf(stderr, "cgrid vjp: needs --seed FILE and -o FILE\n");
    return CLI_USAGE;
  }
  double *u = NULL, *g = calloc(ndv + 1, sizeof(double));
  int rc = cli_agree(read_rows(a, c, geom, a->seed, &u));
  if (!rc) {
    const double *uu = u;
    cgrid_status st = cgrid_model_vjp(m, 1, &geom, &uu, g, ndv);
    rc = cli_agree(st ? cli_fail("vjp", NULL, st) : CLI_OK);
  }
  if (!rc) rc = write_dv_rank0("vjp", a->out, m, g, "cgrid vjp: dF/dD, summed over the ranks");
  double sec;
  cgrid_model_comm_stats(m, &sec, NULL, NULL);
  if (!rc) printf("vjp: %d design variables written to %s (%d ranks)\n", ndv, a->out, g_size);
  free(u);
  free(g);
  return rc;
}

static int do_fit(const margs *a, cgrid_case c, cgrid_model m, int ndv) {
  const char *eq = a->target ? strchr(a->target, '=') : NULL;
  if (!eq || !a->out) {
    fprintf(stderr, "cgrid fit: needs --target GEOM=FILE and -o FILE\n");
    return CLI_USAGE;
  }
  char name[256];
  snprintf(name, sizeof name, "%.*s", (int)(eq - a->target), a->target);
  cgrid_geometry geom;
  cgrid_status st = cgrid_model_find_geometry(m, name, &geom);
  if (st) return cli_fail("fit", NULL, st);
  margs b = *a;
  b.seed = NULL;
  double *t = NULL, *D = calloc(ndv + 1, sizeof(double));
  int rc = cli_agree(read_rows(&b, c, geom, eq + 1, &t));
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  o.tikhonov = a->tikhonov;
  if (a->rcond >= 0) o.rcond = a->rcond;
  cgrid_fit_info fi;
  cgrid_geometry_info in;
  cgrid_geometry_get_info(geom, &in);
  if (!rc) {
    st = cgrid_model_fit(m, geom, t, in.npts * in.dim, &o, D, ndv, &fi);
    rc = cli_agree(st ? cli_fail("fit", NULL, st) : CLI_OK);
  }
  if (!rc)
    rc = write_dv_rank0("fit", a->out, m, D, "cgrid fit: least squares over the ranks (TSQR)");
  if (!rc)
    printf(
        "fit of %s over %d ranks: rms %.6e -> %.6e; rank %d of %d, sigma %.3e..%.3e, "
        "condition %.3e (kept %d, %.3e)\n",
        in.name, g_size, fi.rms0, fi.rms, fi.rank, ndv, fi.sigma_max, fi.sigma_min, fi.cond,
        fi.kept, fi.cond_kept);
  free(t);
  free(D);
  return rc;
}

static int run(margs *a, int argc, char **argv) {
  int rc = parse(argc, argv, a);
  if (rc) return rc < 0 ? CLI_OK : rc;
  cgrid_case c = NULL;
  cgrid_status st = cgrid_case_load_mpi(a->case_path, a->device, MPI_COMM_WORLD, &c);
  if (st) return cli_fail(a->cmd, NULL, st); /* on every rank */
  cgrid_model m = cgrid_case_model(c);
  double t0 = MPI_Wtime();
  if ((st = cgrid_model_build(m))) rc = cli_fail(a->cmd, NULL, st); /* on every rank */
  int ndv = 0;
  cgrid_model_num_dvs(m, &ndv);
  cgrid_geometry geom = NULL;
  int needs_geom = !strcmp(a->cmd, "jacobian") || !strcmp(a->cmd, "vjp");
  if (!rc && needs_geom) rc = pick_geometry(a, m, &geom); /* the same on every rank */
  if (rc) {
  } else if (!strcmp(a->cmd, "build")) {
    double sec;
    uint64_t bytes;
    cgrid_model_comm_stats(m, &sec, &bytes, NULL);
    cgrid_kernel_cache_stats tc;
    cgrid_model_table_cache_stats(m, &tc);
    printf(
        "built over %d ranks in %.3f s (%d design variables; communication %.3f s, %llu bytes "
        "sent by rank 0; table cache of rank 0: %d hits, %d misses, %d written)\n",
        g_size, MPI_Wtime() - t0, ndv, sec, (unsigned long long)bytes, tc.hits, tc.misses,
        tc.written);
  } else if (!strcmp(a->cmd, "deform"))
    rc = do_deform(a, c, m, ndv);
  else if (!strcmp(a->cmd, "jacobian"))
    rc = do_jacobian(a, m, geom, ndv);
  else if (!strcmp(a->cmd, "vjp"))
    rc = do_vjp(a, c, m, geom, ndv);
  else
    rc = do_fit(a, c, m, ndv);
  cgrid_case_destroy(&c);
  return rc;
}

int cli_mpi_main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  if (g_rank > 0 && !freopen("/dev/null", "w", stdout)) return CLI_FAIL; /* rank 0 prints */
  static const char *const cmds[] = {"build", "deform", "jacobian", "vjp", "fit", NULL};
  const char *cmd = argc > 1 ? argv[1] : "";
  int known = 0;
  for (int i = 0; cmds[i]; i++) known |= !strcmp(cmd, cmds[i]);
  int rc;
  if (!known) {
    if (g_rank == 0)
      fprintf(stderr,
              "cgrid: '%s' does not run over MPI ranks (build, deform, jacobian, vjp, "
              "fit do); run it without mpirun\n%s",
              cmd, usage_text);
    rc = CLI_USAGE;
  } else {
    margs a = {.cmd = cmd, .rcond = -1};
    rc = cli_agree(run(&a, argc - 1, argv + 1));
  }
  fflush(stdout);
  MPI_Finalize();
  return rc;
}
#else
typedef int cli_mpi_unused; /* ISO C: no empty translation unit */
#endif
