/* Measures a PNG for tests/cli_plot_test.sh, read with cairo.
 *
 * usage: png_measure FILE
 * prints: width height nonwhite bar_colours left_dark
 *   nonwhite     fraction of pixels that are not white (the background)
 *   bar_colours  most distinct colours in one column of the right 11 % of
 *                the picture: where cgrid's colour bar is in pictures 800
 *                pixels wide or wider (the plot ends before 0.89 W)
 *   left_dark    dark pixels (every channel below 100) in the left 6 %:
 *                the numbers and label of the y axis in 2-D pictures
 * Exit 2 when cairo cannot read FILE as a PNG. */
#include <cairo.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: png_measure FILE\n");
    return 2;
  }
  cairo_surface_t *s = cairo_image_surface_create_from_png(argv[1]);
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    fprintf(stderr, "png_measure: %s: %s\n", argv[1],
            cairo_status_to_string(cairo_surface_status(s)));
    return 2;
  }
  int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  int stride = cairo_image_surface_get_stride(s);
  const unsigned char *data = cairo_image_surface_get_data(s);
  uint32_t *col = malloc((size_t)h * sizeof *col);
  if (!col || w < 1 || h < 1) return 2;
#define PX(x, y) (*(const uint32_t *)(data + (size_t)(y)*stride + 4 * (size_t)(x)) & 0xffffffu)
  size_t nonwhite = 0, dark = 0;
  int bar = 0;
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint32_t p = PX(x, y);
      nonwhite += p != 0xffffffu;
      if (x < 0.06 * w && (p >> 16 & 255) < 100 && (p >> 8 & 255) < 100 && (p & 255) < 100) dark++;
    }
  for (int x = (int)(0.89 * w); x < w; x++) {
    for (int y = 0; y < h; y++) col[y] = PX(x, y);
    qsort(col, h, sizeof *col, cmp_u32);
    int distinct = 1;
    for (int y = 1; y < h; y++) distinct += col[y] != col[y - 1];
    if (distinct > bar) bar = distinct;
  }
  printf("%d %d %.4f %d %zu\n", w, h, (double)nonwhite / ((double)w * h), bar, dark);
  free(col);
  cairo_surface_destroy(s);
  return 0;
}
