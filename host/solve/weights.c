/* Weight rules of the smoother by name: everything but the weights
 * themselves (smooth.c, node_weight) comes from CGRID_WEIGHT_LIST. */
#include <stdio.h>

#include "cgrid_impl.h"

static const char *const names[CGRID_WEIGHT_COUNT + 1] = {
#define CGRID_WEIGHT_NAME(id, name, coords, doc) name,
    CGRID_WEIGHT_LIST(CGRID_WEIGHT_NAME)
#undef CGRID_WEIGHT_NAME
        NULL};
static const unsigned char needs_coords[CGRID_WEIGHT_COUNT] = {
#define CGRID_WEIGHT_COORDS(id, name, coords, doc) coords,
    CGRID_WEIGHT_LIST(CGRID_WEIGHT_COORDS)
#undef CGRID_WEIGHT_COORDS
};

const char *const *cgrid_weight_names(void) {
  return names;
}

int cgrid_weight_valid(cgrid_weight w) {
  return w >= 0 && w < CGRID_WEIGHT_COUNT;
}

const char *cgrid_weight_name(cgrid_weight w) {
  return cgrid_weight_valid(w) ? names[w] : "?";
}

int cgrid_weight_needs_coords(cgrid_weight w) {
  return cgrid_weight_valid(w) && needs_coords[w];
}

const char *cgrid_weight_legend(char *buf, size_t size) {
  size_t used = 0;
  buf[0] = '\0';
  for (int w = 0; w < CGRID_WEIGHT_COUNT && used < size; w++)
    used += (size_t)snprintf(buf + used, size - used, "%s%s=%d", w ? ", " : "", names[w], w);
  return buf;
}
