/* The table cache on disk. Entry layout (host byte order):
 *   "CGRIDTB1" | key[2] u64 | nnodes u64 | ncol u64 | checksum u64 | doubles
 * the doubles: the grid's node frame F (9) and origin (3), its description
 * in that frame (table_key.c), then the table in the grid's own axes.
 * Written once under its content key (temp + fsync + rename), so processes
 * building the same table at once both succeed and never see a torn file. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "model_impl.h"

static const char tmagic[8] = {'C', 'G', 'R', 'I', 'D', 'T', 'B', '1'};

cgrid_status cgrid_cache_folder(int kind, char *buf, size_t n) {
  CGRID_CHECK(buf && n > 0 && (kind == 0 || kind == 1), CGRID_ERR_INVALID_ARG,
              "cache kind must be 0 (kernels) or 1 (tables)");
  const char *x = getenv("XDG_CACHE_HOME"), *home = getenv("HOME"),
             *tdir = getenv("CGRID_TABLE_CACHE_DIR");
  if (kind == 1 && tdir && *tdir) snprintf(buf, n, "%s", tdir);
  else if (x && *x) snprintf(buf, n, "%s/cgrid%s", x, kind ? "/tables" : "");
  else if (home && *home) snprintf(buf, n, "%s/.cache/cgrid%s", home, kind ? "/tables" : "");
  else return CGRID_ERR(CGRID_ERR_IO, "no cache folder: neither XDG_CACHE_HOME nor HOME is set");
  return cgrid_make_folder(buf);
}

cgrid_status cgrid_model_set_table_cache(cgrid_model m, int enabled) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  m->table_cache = enabled ? 1 : -1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_table_cache_stats(cgrid_model m, cgrid_kernel_cache_stats *st) {
  CGRID_CHECK(m && st, CGRID_ERR_INVALID_ARG, "model or output is NULL");
  *st = m->tc;
  return CGRID_SUCCESS;
}

int cgrid_table_cache_enabled(const struct cgrid_model_s *m) {
  if (m->table_cache) return m->table_cache > 0;
  const char *e = getenv("CGRID_TABLE_CACHE");
  return !(e && !strcmp(e, "0"));
}

static void entry_path(const uint64_t *key, char *path, size_t n) {
  char dir[4000];
  if (cgrid_cache_folder(1, dir, sizeof dir) != CGRID_SUCCESS) {
    path[0] = '\0';
    cgrid_error_clear();
    return;
  }
  snprintf(path, n, "%s/%016llx%016llx.tbl", dir, (unsigned long long)key[0],
           (unsigned long long)key[1]);
}

/* An entry is checked on a read-only mapping of the file (no scratch copy)
 * and copied into the caller's table only when every check passes: a
 * damaged entry never touches the caller's data. */
int cgrid_table_cache_load(struct cgrid_model_s *m, const cgrid_table_id *id, size_t nn,
                           size_t ncol, double *table) {
  if (!cgrid_table_cache_enabled(m)) return 0;
  const uint64_t *key = id->key;
  char path[4200];
  entry_path(key, path, sizeof path);
  if (!path[0]) return 0;
  int fd = open(path, O_RDONLY);
  if (fd < 0) {
    m->tc.misses++;
    return 0;
  }
  const size_t head = 8 + 5 * sizeof(uint64_t), count = 12 + id->ndesc + nn * ncol;
  int other = 0; /* intact, but another grid's (same coarse shape) */
  const char *why = NULL;
  struct stat sb;
  void *map = MAP_FAILED;
  if (fstat(fd, &sb) != 0)
    why = "cannot stat";
  else if ((size_t)sb.st_size < head)
    why = "bad magic or short header";
  else if ((map = mmap(NULL, (size_t)sb.st_size, PROT_READ, MAP_PRIVATE, fd, 0)) == MAP_FAILED)
    why = "cannot map";
  close(fd);
  if (!why) {
    const char *b = map;
    uint64_t hdr[5];
    memcpy(hdr, b + 8, sizeof hdr);
    if (memcmp(b, tmagic, 8))
      why = "bad magic or short header";
    else if (hdr[0] != key[0] || hdr[1] != key[1])
      why = "key mismatch";
    else if (hdr[2] != nn || hdr[3] != ncol)
      why = "shape mismatch";
    else if ((size_t)sb.st_size < head + count * sizeof(double))
      why = "truncated";
    else if ((size_t)sb.st_size > head + count * sizeof(double))
      why = "trailing bytes";
    else if (cgrid_checksum(b + head, count * sizeof(double)) != hdr[4])
      why = "checksum mismatch";
    else {
      double *d; /* the doubles, aligned */
      if (cgrid_calloc(count, sizeof(double), &d) != CGRID_SUCCESS) {
        cgrid_error_clear();
        why = "out of memory";
      } else {
        memcpy(d, b + head, count * sizeof(double));
        if (!cgrid_table_id_match(id, d + 12))
          other = 1;
        else
          cgrid_table_id_turn(id, d, d + 9, d + 12 + id->ndesc, nn * ncol / id->dim, table);
        free(d);
      }
    }
  }
  if (map != MAP_FAILED) munmap(map, (size_t)sb.st_size);
  if (other) {
    m->tc.misses++;
    cgrid_debug("table cache: %s holds another grid's table; rebuilding", path);
    return 0;
  }
  if (why) {
    m->tc.rejected++;
    m->tc.misses++;
    cgrid_debug("table cache: rejected %s (%s); rebuilding", path, why);
    return 0;
  }
  utimensat(AT_FDCWD, path, NULL, 0); /* recently used: kept by the eviction */
  m->tc.hits++;
  cgrid_debug("table cache: loaded %s", path);
  return 1;
}

/* The cache replaces or deletes only its own files: a regular file (not a
 * link) named "<32 hex digits>.tbl" that starts with the magic, or a prefix
 * of it (torn). Anything else, an input file placed there included, stays. */
static int own_entry(const char *dir, const char *name) {
  size_t n = strlen(name);
  if (n != 36 || strcmp(name + 32, ".tbl") || strspn(name, "0123456789abcdef") != 32) return 0;
  char p[4400], head[8];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  int fd = open(p, O_RDONLY | O_NOFOLLOW);
  if (fd < 0) return errno == ENOENT;
  struct stat st;
  ssize_t got = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) ? read(fd, head, sizeof head) : -1;
  close(fd);
  return got >= 0 && !memcmp(head, tmagic, (size_t)got);
}

typedef struct {
  char name[300];
  off_t size;
  time_t mtime;
} entry;

static int by_age(const void *a, const void *b) {
  const entry *x = a, *y = b;
  return (x->mtime > y->mtime) - (x->mtime < y->mtime);
}

/* Least recently used entries go first until the folder fits the cap. */
static void evict(const char *dir) {
  const char *e = getenv("CGRID_TABLE_CACHE_MAX_MB");
  double cap = (e && atof(e) > 0 ? atof(e) : 2048.0) * 1048576.0;
  DIR *d = opendir(dir);
  if (!d) return;
  entry *list = NULL;
  size_t n = 0, capn = 0;
  double total = 0;
  struct dirent *de;
  while ((de = readdir(d))) {
    char p[4400];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, de->d_name);
    if (!own_entry(dir, de->d_name) || stat(p, &st) != 0) continue;
    if (n == capn) {
      capn = capn ? 2 * capn : 64;
      entry *nl = realloc(list, capn * sizeof *nl);
      if (!nl) break;
      list = nl;
    }
    snprintf(list[n].name, sizeof list[n].name, "%s", de->d_name);
    list[n].size = st.st_size;
    list[n].mtime = st.st_mtime;
    total += st.st_size;
    n++;
  }
  closedir(d);
  qsort(list, n, sizeof *list, by_age);
  for (size_t i = 0; i < n && total > cap; i++) {
    char p[4400];
    snprintf(p, sizeof p, "%s/%s", dir, list[i].name);
    if (unlink(p) == 0) {
      total -= list[i].size;
      cgrid_debug("table cache: evicted %s", p);
    }
  }
  free(list);
}

void cgrid_table_cache_store(struct cgrid_model_s *m, const cgrid_table_id *id, size_t nn,
                             size_t ncol, const double *table) {
  if (!cgrid_table_cache_enabled(m)) return;
  const uint64_t *key = id->key;
  char path[4200];
  entry_path(key, path, sizeof path);
  if (!path[0]) return;
  char *slash = strrchr(path, '/');
  *slash = '\0';
  int own = own_entry(path, slash + 1);
  *slash = '/';
  if (!own) {
    cgrid_debug("table cache: %s is not a cache entry; left alone", path);
    return;
  }
  cgrid_atomic_file af;
  if (cgrid_atomic_open(&af, path) != CGRID_SUCCESS) {
    cgrid_debug("table cache: %s", cgrid_last_error());
    cgrid_error_clear();
    return;
  }
  const size_t count = 12 + id->ndesc + nn * ncol; /* frame, description, table */
  double *d;
  if (cgrid_calloc(count, sizeof(double), &d) != CGRID_SUCCESS) {
    cgrid_atomic_close(&af, 0);
    cgrid_error_clear();
    return;
  }
  memcpy(d, id->F, sizeof id->F);
  memcpy(d + 9, id->o, sizeof id->o);
  memcpy(d + 12, id->desc, id->ndesc * sizeof(double));
  memcpy(d + 12 + id->ndesc, table, nn * ncol * sizeof(double));
  uint64_t hdr[5] = {key[0], key[1], nn, ncol, cgrid_checksum(d, count * sizeof(double))};
  fwrite(tmagic, 1, 8, af.f);
  fwrite(hdr, 8, 5, af.f);
  fwrite(d, sizeof(double), count, af.f);
  free(d);
  if (cgrid_atomic_close(&af, 1) == CGRID_SUCCESS) {
    m->tc.written++;
    cgrid_debug("table cache: wrote %s", path);
    *slash = '\0';
    evict(path);
  } else {
    cgrid_debug("table cache: %s", cgrid_last_error());
    cgrid_error_clear();
  }
}
