/* Prefix of the smooth_blk program (smooth.cl): the blocked multigrid
 * cycle in double, its defect pass and its packing (host/backend_cl_mg.c). */
#define CGRID_BLK 1
