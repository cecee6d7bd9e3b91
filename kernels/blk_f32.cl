/* Prefix of the smooth_f32 program (smooth.cl built again): the blocked
 * multigrid cycle in float, for the corrections of mixed-precision cycles
 * (host/backend_cl_mg.c). */
#define CGRID_BLK 1
#define CGRID_BLK_F32 1
