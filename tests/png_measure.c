/* Measures the PNG pictures of tests/cli_plot_test.sh, read with cairo.
 *
 * usage: png_measure FILE
 * prints: width height nonwhite bar_colours left_dark red edge
 *   nonwhite     fraction of pixels that are not white (the background)
 *   bar_colours  most distinct colours in one column of the right 11 % of
 *                the picture: where cgrid's colour bar is in pictures 800
 *                pixels wide or wider (the plot ends before 0.89 W)
 *   left_dark    dark pixels (every channel below 100) in the left 6 %:
 *                the numbers and label of the y axis in 2-D pictures
 *   red          fraction of reddish pixels (red above green and blue by
 *                more than 60): the colour of deformed geometries
 *   edge         non-white pixels in the outermost two rows and columns:
 *                a label cut by the picture's edge
 * usage: png_measure FILE OTHER
 * prints: the fraction of pixels that differ between the two pictures in
 *   their common width and height less the bottom 7 % of the width (the
 *   caption line of 3-D views)
 * Exit 2 when cairo cannot read a file as a PNG. */
#include <cairo.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct {
  cairo_surface_t *s;
  const unsigned char *data;
  int w, h, stride;
} picture;

static picture load(const char *path) {
  picture p = {cairo_image_surface_create_from_png(path), NULL, 0, 0, 0};
  if (cairo_surface_status(p.s) != CAIRO_STATUS_SUCCESS) {
    fprintf(stderr, "png_measure: %s: %s\n", path,
            cairo_status_to_string(cairo_surface_status(p.s)));
    exit(2);
  }
  p.data = cairo_image_surface_get_data(p.s);
  p.w = cairo_image_surface_get_width(p.s);
  p.h = cairo_image_surface_get_height(p.s);
  p.stride = cairo_image_surface_get_stride(p.s);
  return p;
}

/* RGB of pixel (x, y) as 0xRRGGBB */
static uint32_t px(const picture *p, int x, int y) {
  return *(const uint32_t *)(p->data + (size_t)y * p->stride + 4 * (size_t)x) & 0xffffffu;
}

static int cmp_u32(const void *a, const void *b) {
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

static int compare(const picture *a, const picture *b) {
  int w = a->w < b->w ? a->w : b->w, h = a->h < b->h ? a->h : b->h;
  h -= (int)(0.07 * w);
  size_t differ = 0;
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) differ += px(a, x, y) != px(b, x, y);
  printf("%.4f\n", h > 0 ? (double)differ / ((double)w * h) : 0.0);
  return 0;
}

static int measure(const picture *p) {
  uint32_t *col = malloc((size_t)(p->h > 0 ? p->h : 1) * sizeof *col);
  if (!col) return 2;
  size_t nonwhite = 0, dark = 0, red = 0, edge = 0;
  int bar = 0;
  for (int y = 0; y < p->h; y++)
    for (int x = 0; x < p->w; x++) {
      uint32_t c = px(p, x, y);
      nonwhite += c != 0xffffffu;
      int r = c >> 16 & 255, g = c >> 8 & 255, b = c & 255;
      red += r > g + 60 && r > b + 60;
      edge += c != 0xffffffu && (x < 2 || y < 2 || x >= p->w - 2 || y >= p->h - 2);
      dark += x < 0.06 * p->w && (c >> 16 & 255) < 100 && (c >> 8 & 255) < 100 && (c & 255) < 100;
    }
  for (int x = (int)(0.89 * p->w); x < p->w; x++) {
    for (int y = 0; y < p->h; y++) col[y] = px(p, x, y);
    qsort(col, p->h, sizeof *col, cmp_u32);
    int distinct = 1;
    for (int y = 1; y < p->h; y++) distinct += col[y] != col[y - 1];
    if (distinct > bar) bar = distinct;
  }
  double area = (double)p->w * p->h;
  printf("%d %d %.4f %d %zu %.4f %zu\n", p->w, p->h, nonwhite / area, bar, dark, red / area, edge);
  free(col);
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 2 && argc != 3) {
    fprintf(stderr, "usage: png_measure FILE [OTHER]\n");
    return 2;
  }
  picture a = load(argv[1]), b;
  int rc = argc == 3 ? (b = load(argv[2]), compare(&a, &b)) : measure(&a);
  if (argc == 3) cairo_surface_destroy(b.s);
  cairo_surface_destroy(a.s);
  return rc;
}
