/* cgrid_all_finite on arrays long enough to be scanned on all cores in
 * blocks: it reports the lowest non-finite index (what the serial scan
 * reports), wherever the bad values lie (first and last entry, both sides
 * of a block boundary, several blocks at once), and none for an all-finite
 * array. */
#include <math.h>

#include "cgrid_impl.h"
#include "test_util.h"

enum { N = (1 << 20) + 77 };

int main(void) {
  double *x = malloc(N * sizeof(double));
  T_CHECK(x != NULL, "out of memory");
  for (size_t i = 0; i < N; i++) x[i] = (double)i;
  size_t bad = 12345;
  T_CHECK(cgrid_all_finite(x, N, &bad) && bad == 12345, "finite array reported bad (%zu)", bad);
  /* sets of bad indices; the lowest of each must be reported */
  static const size_t sets[][3] = {{0, 5, N - 1},          {N - 1, N - 1, N - 1},
                                   {65535, 65536, 900000}, {65536, 65535, 131072},
                                   {700001, 300000, 1000}, {N - 78, N - 2, N - 78}};
  for (size_t s = 0; s < sizeof sets / sizeof sets[0]; s++) {
    size_t lowest = N;
    for (int k = 0; k < 3; k++) {
      x[sets[s][k]] = k == 1 ? INFINITY : NAN;
      lowest = sets[s][k] < lowest ? sets[s][k] : lowest;
    }
    T_CHECK(!cgrid_all_finite(x, N, &bad) && bad == lowest, "set %zu: reported %zu, lowest %zu", s,
            bad, lowest);
    for (int k = 0; k < 3; k++) x[sets[s][k]] = (double)sets[s][k];
  }
  free(x);
  return t_finish("test_finite_scan");
}
