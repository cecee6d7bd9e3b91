/* Internals of the control-grid model (layer 2): never includes a device API. */
#ifndef CGRID_MODEL_IMPL_H
#define CGRID_MODEL_IMPL_H

#include "cgrid_impl.h"

#define CGRID_NAME_MAX 64

/* A design point: its parameters on every axis (an end is exactly 0 or 1)
 * and where it was numbered first. */
typedef struct {
  double s[3];
  int face;     /* first face that numbered it; -1: algebraic, -2: interior (index in st[0]) */
  int st[2];    /* its station indices along that face's tangential axes */
} cgrid_dpoint;

struct cgrid_grid_s {
  struct cgrid_model_s *model;
  char name[CGRID_NAME_MAX];
  int dim, n[3], periodic[3];
  size_t nnodes;
  double *x;
  cgrid_weight weight;
  int has_opts;
  cgrid_solve_opts opts;    /* used when has_opts, else the model's */
  cgrid_face_type face[6];
  cgrid_direction dir[6];
  double dirvec[6][3];
  char dirgeom[6][CGRID_NAME_MAX];
  int smooth[6];            /* face smoothing on */
  int nst_face[6];
  double *st_face[6]; /* 2-D station lists per face */
  int nst_axis[3];
  double *st_axis[3]; /* 3-D station lists per axis */
  /* products of build */
  int nint;                 /* interior design variables */
  size_t *int_ptr;          /* nint+1 offsets into int_nodes */
  int64_t *int_nodes;
  double (*int_dir)[3];
  char (*int_name)[2 * CGRID_NAME_MAX];
  unsigned char *imask;     /* nnodes: nodes of interior variables (after build prep) */
  int nalg;
  cgrid_algebraic_dv *alg;
  char (*alg_name)[2 * CGRID_NAME_MAX];
  int ndp;
  cgrid_dpoint *dp;
  int *face_dp[6];          /* per design face: station combo -> design point, -1 none */
  int dv0;                  /* model-wide index of its first design point */
  unsigned char *dirichlet; /* nnodes */
  size_t nfixed_nodes;      /* Dirichlet nodes from fixed points */
  double *table;            /* nnodes*ndp*dim (NULL when table_free) */
  int table_free;           /* deform/JVP by one solve, VJP by one adjoint solve */
  size_t nbd;               /* boundary data entries (table-free mode) */
  uint32_t *bd_node, *bd_col; /* node, column p*dim+c; by node, then column */
  double *bd_val;
  cgrid_smoother sm;        /* kept for the solves of table-free mode */
  double *tf_u;             /* nnodes*dim scratch */
  int nkeep;                /* with MPI, keep-columns mode (docs/mpi.md): table is */
  int *keep;                /* nnodes x nkeep, the columns keep[0..nkeep) of this rank */
  double *field;            /* nnodes*dim, last deform (read back on demand) */
  int field_stale;          /* the device holds a newer field than `field` */
  cgrid_buf dtable, dfield, dv, dgnode, dgcol, dgpart;
  /* rows (row.c): a rigid copy x = R x_lead + t of an earlier grid with
   * the same set-up solves no table of its own (docs/rows.md) */
  struct cgrid_grid_s *lead;     /* NULL: its own table */
  double R[9], t[3];             /* the motion from lead, when lead is set */
  struct cgrid_grid_s *copy_src; /* cgrid_grid_copy: the source (a hint for rows) */
  double copy_R[9], copy_t[3];   /* the motion from copy_src */
  int copy_set, copy_k;          /* case copies: block tag (> 0) and copy index */
  int in_row;                    /* its field comes from its row (row.c) */
};

struct cgrid_geometry_s {
  struct cgrid_model_s *model;
  char name[CGRID_NAME_MAX];
  int dim;
  size_t npts;
  double *x0, *x, *normals;
  int nper;
  size_t ncells;
  int64_t *conn;
  unsigned char *fixed; /* npts flags, NULL if none */
  cgrid_buf dx0, dx, du;
  int copy_set, copy_k; /* case copies: block tag (> 0) and copy index */
  const struct cgrid_geometry_s *copy_src; /* cgrid_geometry_copy: the first source */
  double copy_R[9], copy_t[3];             /* the motion from copy_src */
};

typedef struct {
  cgrid_grid g;
  cgrid_geometry geom;
  int moves;
  int optional;  /* dropped (moves = 0) when no point lies inside */
  int64_t *cell;
  double *xi;
  cgrid_location_report report;
  cgrid_interp ip;
  int row;      /* row.c: the row whose one interpolation covers it, -1 none */
  size_t slot0; /* its first slot in that row's stack */
  int loc_src;  /* row_locate.c: the association whose location it took, -1 its own */
} cgrid_assoc;

/* A row: grids g[0] (the lead, which has the table) .. g[n-1], each a
 * rigid motion of the lead; their associations' points stacked so that
 * each product is one interpolation launch (row.c). */
typedef struct {
  int n;
  struct cgrid_grid_s **g;
  int shared;    /* every copy's design points have the lead's link rows */
  size_t nslots; /* stacked points */
  cgrid_interp ip;
  cgrid_buf dfield, dout, dseed, dgnode, dtmp, dv;
  double *hfield; /* n*nnodes*fs: the stacked field */
  double *hout;   /* nslots*dim: the last stacked W field */
  double *hg;     /* n*nnodes*dim: the last stacked W^T u */
  double *hseed;  /* nslots*dim, aligned: the last stacked VJP seed (made on first use) */
  int transposed; /* ip's node lists, dseed, dgnode and hg made (by the first VJP) */
} cgrid_row;

struct cgrid_ffd_s {
  struct cgrid_model_s *model;
  char name[CGRID_NAME_MAX];
  int n[3], basis, degree[3];        /* per axis, as the basis uses it (Bernstein: n-1) */
  double origin[3], length[3], R[9]; /* columns: the box's unit axes */
  int dv0;
  double *P;                         /* ncp*3 physical displacements */
  cgrid_buf dP, dG;
};

typedef struct {
  cgrid_ffd f;
  cgrid_geometry geom;
  double *u;
  int32_t *in;
  size_t ninside;
  cgrid_ffd_points fp;
} cgrid_ffd_assoc;

/* A user-defined design variable: drives design points (by their default
 * names) with scale factors. */
typedef struct {
  char name[2 * CGRID_NAME_MAX];
  int n;
  char (*targets)[2 * CGRID_NAME_MAX];
  double *scale;
} cgrid_dvdef;

typedef struct {
  char name[2 * CGRID_NAME_MAX];
  double lo, hi;
} cgrid_bound;

struct cgrid_model_s {
  int ndef, nbound;
  cgrid_dvdef *defs;
  cgrid_bound *bounds;
  int ndp_total;                             /* design points over all grids */
  size_t *lptr;                              /* design point -> (dv, scale), CSR */
  int *lk;
  double *ls;
  double *vdp;                               /* scratch: design-point values */
  double *dv_lo, *dv_hi;                     /* bounds per design variable */
  int nffd, nffd_assoc;
  cgrid_ffd *ffds;
  cgrid_ffd_assoc *ffd_assoc;
  cgrid_context ctx;
  int ngrids, ngeoms, nassoc;
  cgrid_grid *grids;
  cgrid_geometry *geoms;
  cgrid_assoc *assoc;
  cgrid_solve_opts opts;
  int ndv;
  char (*dv_names)[2 * CGRID_NAME_MAX];
  int prepared, built;
  int table_cache; /* 1 on */
  int table_f32;   /* device tables as float32 */
  cgrid_table_mode table_mode;
  uint64_t table_cap; /* bytes; 0: a quarter of the device memory */
  cgrid_kernel_cache_stats tc;
  cgrid_progress_fn progress;
  void *progress_user;
  struct cgrid_par_s *par; /* the MPI communicator (host/mpi/mpi.c); NULL: one process */
  int nrows;
  cgrid_row *rows;
  int tables_solved, tables_loaded, tables_shared; /* last build: solves, cache hits, copies */
  int ncopy_sets;
  int rows_known; /* row.c: cgrid_rows_find ran after the preparation (cgrid check) */
};

/* The solver settings of grid g: its own, else the model's. */
static inline const cgrid_solve_opts *cgrid_grid_opts(const struct cgrid_grid_s *g) {
  return g->has_opts ? &g->opts : &g->model->opts;
}

/* grid.c */
/* What an association's interpolation reads as x_in for base: its copy of
 * x0 in slot order when base is the geometry's x0 and the points are
 * sorted (read in order, not scattered), else base. */
const cgrid_buf *cgrid_assoc_base(const cgrid_assoc *a, const cgrid_buf *base);
size_t cgrid_grid_ncells(const struct cgrid_grid_s *g, int *nc);
/* Corner nodes (2^dim) of linear cell index c, corner bit a = +1 on axis a. */
void cgrid_grid_cell_corners(const struct cgrid_grid_s *g, size_t c, size_t *corner);
cgrid_status cgrid_grid_check_cells(const struct cgrid_grid_s *g);
/* design.c */
/* Number the design points of g (docs/numerics.md section 2 order). */
cgrid_status cgrid_design_number(struct cgrid_grid_s *g);
/* Boundary data of every design point: u[node*ncol + p*dim + c] (ncol =
 * ndp*dim) by the face interpolation, directions and the shared-node rule;
 * zero elsewhere and at nodes in `held` (internal Dirichlet nodes). */
cgrid_status cgrid_design_assemble(const struct cgrid_grid_s *g, const unsigned char *held,
                                   double *u);
/* The same, one node at a time: emit(user, node, row) with row[ncol] to
 * be added to that node's boundary data (a node may come twice: its faces,
 * then an interior variable). */
typedef cgrid_status (*cgrid_row_fn)(void *user, size_t node, const double *row);
cgrid_status cgrid_design_assemble_rows(const struct cgrid_grid_s *g, const unsigned char *held,
                                        cgrid_row_fn emit, void *user);
/* Unit direction of face f at node (i,j,k). */
cgrid_status cgrid_design_direction(const struct cgrid_grid_s *g, int f, const int *ijk,
                                    double *dir);
const char *cgrid_face_name(int f);
/* locate.c */
cgrid_status cgrid_locate_points(const struct cgrid_grid_s *g, size_t npts, const double *x,
                                 int64_t *cell, double *xi, cgrid_location_report *rep);
/* The same answer by the reference scan: in_cell on every candidate cell of
 * the point's bin, in ascending order (kept for tests and benchmarks). */
cgrid_status cgrid_locate_points_ref(const struct cgrid_grid_s *g, size_t npts, const double *x,
                                     int64_t *cell, double *xi, cgrid_location_report *rep);
void cgrid_cell_weights(int dim, const double *xi, double *w);
/* ffd.c: hooks called by the model */
size_t cgrid_ffd_ncp(const struct cgrid_ffd_s *f);
cgrid_status cgrid_ffd_prepare(struct cgrid_model_s *m);
cgrid_status cgrid_ffd_build(struct cgrid_model_s *m);
void cgrid_ffd_free_all(struct cgrid_model_s *m);
/* Upload physical displacements of every FFD for design vector D. */
cgrid_status cgrid_ffd_fields(struct cgrid_model_s *m, const double *D);
/* Apply every FFD associated with geom: in -> out; *applied counts them. */
cgrid_status cgrid_ffd_accumulate(struct cgrid_model_s *m, struct cgrid_geometry_s *geom,
                                  const cgrid_buf *in, cgrid_buf *out, int *applied);
/* out[k] += (J_ffd^T s)_k for geom's seeds s in the buffer seed. */
cgrid_status cgrid_ffd_vjp(struct cgrid_model_s *m, struct cgrid_geometry_s *geom, double *out,
                           const cgrid_buf *seed);
/* table_key.c: what a table cache entry is filed under and holds to be
 * matched (docs/numerics.md, "Table cache key"): the grid in a frame of
 * its own nodes, so that a rigid motion of the grid finds the entry. */
typedef struct {
  uint64_t key[2]; /* the file name: exact set-up, coarse frame-free shape */
  double F[9], o[3]; /* the grid's node frame (columns) and origin */
  double *desc;      /* nodes, then the nonzero boundary rows, in that frame */
  size_t ndesc, nx;  /* doubles in desc; of them, node coordinates */
  double tol_x, tol_b; /* match tolerances of nodes and boundary data */
  int dim;
} cgrid_table_id;
cgrid_status cgrid_table_key(const struct cgrid_grid_s *g, const cgrid_solve_opts *o,
                             const double *bdata, size_t ncol, cgrid_table_id *id);
void cgrid_table_id_free(cgrid_table_id *id);
/* 1 when the stored description matches id's to its tolerances */
int cgrid_table_id_match(const cgrid_table_id *id, const double *desc);
/* the stored table (frame Fs) in id's frame: T = (F Fs^T) Ts per vector;
 * Ts itself, to the bit, when the frames are the same bits */
void cgrid_table_id_turn(const cgrid_table_id *id, const double *Fs, const double *os,
                         const double *Ts, size_t nvec, double *T);
/* table_cache.c */
int cgrid_table_cache_enabled(const struct cgrid_model_s *m);
/* 1 if the entry exists, is intact, matches id and was copied into table. */
int cgrid_table_cache_load(struct cgrid_model_s *m, const cgrid_table_id *id, size_t nn,
                           size_t ncol, double *table);
void cgrid_table_cache_store(struct cgrid_model_s *m, const cgrid_table_id *id, size_t nn,
                             size_t ncol, const double *table);
/* row.c */
/* An orthonormal frame (columns of F) from grid nodes 0, the last node
 * along i and along j (3-D: their cross product third); 0 when degenerate. */
int cgrid_grid_node_frame(const struct cgrid_grid_s *g, double *F);
/* Grids that are rigid copies of an earlier grid with the same set-up get
 * a lead (before the tables); then the rows' stacked interpolation (after
 * the associations' own set-up). */
cgrid_status cgrid_rows_find(struct cgrid_model_s *m);
/* row_locate.c: locate association i's points, or take the location of an
 * earlier association that it is a rigid copy of (cell and xi allocated). */
cgrid_status cgrid_locate_assoc(struct cgrid_model_s *m, int i);
cgrid_status cgrid_rows_group(struct cgrid_model_s *m); /* rows, stacked associations */
cgrid_status cgrid_rows_setup(struct cgrid_model_s *m);
void cgrid_rows_free(struct cgrid_model_s *m);
/* A copy's build: the host field and a device field for unstacked points. */
cgrid_status cgrid_row_copy_buffers(struct cgrid_model_s *m, struct cgrid_grid_s *g);
/* g's table, for a copy the lead's rotated (made on first use). */
cgrid_status cgrid_row_table(struct cgrid_grid_s *g, const double **T);
/* After the leads' fields T v: every row's stacked field (deform: also the
 * copies' host fields), then one interpolation per row into hout. */
cgrid_status cgrid_rows_fields(struct cgrid_model_s *m, int deform);
/* x = (base, or x when NULL) + the rows' W field for the points of geom
 * (one pass); 1 if any row moved it, else x is untouched. */
int cgrid_rows_add(const struct cgrid_model_s *m, const struct cgrid_geometry_s *geom,
                   const double *base, double *x);
/* The rows' part of a deformation of geoms[0..n-1] into x[i] (npts*dim
 * each): x[i] = (moved[i] ? x[i] : x0) + the rows' W field, moved[i] set
 * where a row moves geometry i, and bad[i] the index of the first
 * non-finite value of x[i] (npts*dim: none) where a row wrote it, else
 * SIZE_MAX: one pass over every row point, checked while in cache. */
cgrid_status cgrid_rows_deform(const struct cgrid_model_s *m, int n,
                               struct cgrid_geometry_s *const *geoms, double *const *x,
                               int *moved, size_t *bad);
/* out += the rows' part of the VJP: one transposed interpolation per row. */
cgrid_status cgrid_rows_vjp(struct cgrid_model_s *m, int ngeom, const cgrid_geometry *geoms,
                            const double *const *u, double *out);
/* A shared row's copy: its field of the last deformation, the lead's turned. */
void cgrid_row_copy_field(struct cgrid_grid_s *g);
/* The VJP part of a copy's unstacked association: W^T u in g->dgnode. */
cgrid_status cgrid_row_copy_vjp(struct cgrid_model_s *m, struct cgrid_grid_s *g, double *out);
/* 1 when grid and geometry are copies of one case block with other indices. */
int cgrid_copies_apart(const struct cgrid_grid_s *g, const struct cgrid_geometry_s *geom);
/* link.c */
/* The default name of g's design point p (docs/numerics.md section 2). */
void cgrid_dp_name(const struct cgrid_grid_s *g, int p, char *out, size_t cap);
cgrid_status cgrid_link_prepare(struct cgrid_model_s *m);
void cgrid_link_free(struct cgrid_model_s *m);
/* vdp = L D for every design point */
void cgrid_link_values(const struct cgrid_model_s *m, const double *D, double *vdp);
/* out += L^T g for the design points [dp0, dp0+n) */
void cgrid_link_transpose(const struct cgrid_model_s *m, int dp0, int n, const double *g,
                          double *out);
/* geometry.c */
cgrid_status cgrid_geometry_compute_normals(struct cgrid_geometry_s *g);
/* cgrid_geometry_create without the state check (points added to a built model) */
cgrid_status cgrid_geometry_new(struct cgrid_model_s *m, const char *name, int dim, size_t npts,
                                const double *coords, size_t ncoords, cgrid_geometry *out);
/* model.c: the steps of a build that one late geometry needs too */
cgrid_status cgrid_assoc_add(struct cgrid_model_s *m, cgrid_grid g, cgrid_geometry geom, int moves);
cgrid_status cgrid_interp_setup(struct cgrid_model_s *m, cgrid_assoc *a);
void cgrid_interp_free(cgrid_context ctx, cgrid_interp *ip);
cgrid_status cgrid_geometry_buffers(struct cgrid_model_s *m, struct cgrid_geometry_s *g);
void cgrid_geometry_free(cgrid_context ctx, struct cgrid_geometry_s *g);


/* Bi/trilinear map of a cell: X(xi) and its Jacobian J[r*dim+s] = dX_r/dxi_s
 * from the 2^dim corner coordinates cx (corner bit a = +1 on axis a). */
void cgrid_cell_map(int dim, const double *cx, const double *xi, double *x, double *J);
double cgrid_det(int dim, const double *J);
void cgrid_cell_coords(const struct cgrid_grid_s *g, size_t c, double *cx);
cgrid_status cgrid_model_add_grid(struct cgrid_model_s *m, const char *name, int dim,
                                  const int *n, struct cgrid_grid_s **out);
#endif
