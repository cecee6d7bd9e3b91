/* The curvilinear 3-D grid of the location benchmarks and tests: a 21x11
 * box with wavy rows swept along (0.5, 0.1, 3) with 11 nodes, twisted by
 * 30 degrees about (0.25, 0). */
#ifndef CGRID_TWISTED_GRID_H
#define CGRID_TWISTED_GRID_H

#include <math.h>

#include "cgrid.h"

static inline cgrid_status twisted_grid_create(cgrid_model m, const char *name, cgrid_grid *g) {
  int n2[2] = {21, 11};
  double base[2 * 21 * 11];
  for (int j = 0; j < 11; j++)
    for (int i = 0; i < 21; i++) {
      base[2 * (i + 21 * j)] = -0.25 + 1.5 * i / 20 + 0.02 * j;
      base[2 * (i + 21 * j) + 1] = -0.3 + 0.6 * j / 10 + 0.03 * sin(0.3 * i);
    }
  double sweep[3] = {0.5, 0.1, 3.0}, center[2] = {0.25, 0};
  return cgrid_grid_create_extrude(m, name, n2, base, sizeof base / sizeof base[0], 11, sweep, 30.0,
                                   center, g);
}

#endif
