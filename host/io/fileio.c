/* Atomic file output: readers and crashes never see a half-written file. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cgrid_impl.h"

#define OUTSET_PREFIX ".cgrid-tmp."

/* The file path stands for in messages: an output set's temporary
 * DIR/.cgrid-tmp.PID.NAME is DIR/NAME to the user; other paths as they are. */
static const char *target_of(const char *path, char *buf, size_t n) {
  const char *slash = strrchr(path, '/'), *base = slash ? slash + 1 : path;
  size_t k = strlen(OUTSET_PREFIX);
  if (strncmp(base, OUTSET_PREFIX, k)) return path;
  const char *d = base + k;
  while (*d >= '0' && *d <= '9') d++;
  if (d == base + k || *d != '.') return path;
  snprintf(buf, n, "%.*s%s", (int)(base - path), path, d + 1);
  return buf;
}

cgrid_status cgrid_atomic_open(cgrid_atomic_file *af, const char *path) {
  CGRID_CHECK(path && *path && strlen(path) < sizeof af->path, CGRID_ERR_INVALID_ARG,
              "output path is empty or too long");
  snprintf(af->path, sizeof af->path, "%s", path);
  snprintf(af->tmp, sizeof af->tmp, "%s.tmpXXXXXX", path);
  int fd = mkstemp(af->tmp);
  char t[sizeof af->path];
  CGRID_CHECK(fd >= 0, CGRID_ERR_WRITE, "cannot write '%s': %s", target_of(path, t, sizeof t),
              strerror(errno));
  mode_t mask = umask(0); /* mkstemp makes 0600: give the file the usual mode */
  umask(mask);
  if (fchmod(fd, 0666 & ~mask) != 0) cgrid_debug("fchmod %s: %s", af->tmp, strerror(errno));
  af->f = fdopen(fd, "wb");
  if (!af->f) {
    close(fd);
    unlink(af->tmp);
    return CGRID_ERR(CGRID_ERR_WRITE, "cannot write '%s': %s", target_of(path, t, sizeof t),
                     strerror(errno));
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_atomic_close(cgrid_atomic_file *af, int ok) {
  if (!af->f) return CGRID_ERR(CGRID_ERR_STATE, "file '%s' is not open", af->path);
  int err = 0;
  if (ok) {
    err = fflush(af->f) != 0 || ferror(af->f) || fsync(fileno(af->f)) != 0;
  }
  int saved = errno;
  err |= fclose(af->f) != 0;
  af->f = NULL;
  char t[sizeof af->path];
  if (!ok || err) {
    unlink(af->tmp);
    if (!ok) return CGRID_SUCCESS; /* the caller reports its own error */
    return CGRID_ERR(CGRID_ERR_WRITE, "cannot write '%s': %s",
                     target_of(af->path, t, sizeof t), strerror(saved));
  }
  if (rename(af->tmp, af->path) != 0) {
    saved = errno;
    unlink(af->tmp);
    return CGRID_ERR(CGRID_ERR_WRITE, "cannot write '%s' (renaming its temporary): %s",
                     target_of(af->path, t, sizeof t), strerror(saved));
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_make_folder(const char *dir) {
  CGRID_CHECK(dir && *dir && strlen(dir) < 4096, CGRID_ERR_INVALID_ARG,
              "folder name is empty or too long");
  char buf[4096];
  snprintf(buf, sizeof buf, "%s", dir);
  for (char *p = buf + 1; *p; p++)
    if (*p == '/') {
      *p = '\0';
      mkdir(buf, 0755);
      *p = '/';
    }
  struct stat st;
  CGRID_CHECK(
      mkdir(buf, 0755) == 0 || (errno == EEXIST && stat(buf, &st) == 0 && S_ISDIR(st.st_mode)),
      CGRID_ERR_WRITE, "cannot create folder '%s': %s", dir, strerror(errno));
  return CGRID_SUCCESS;
}

/* ---- output sets: a command's files appear together or not at all ---- */

typedef struct {
  char *path, *tmp; /* tmp: set once the temporary's name was handed out */
  char *dir;        /* folder of path ("." for a bare name) */
  const char *base; /* file name inside dir (points into path) */
} outset_file;

typedef struct {
  dev_t dev;
  ino_t ino;
  char *path;
} outset_input;

struct cgrid_outset_s {
  outset_input *in;
  size_t nin;
  outset_file *out;
  size_t nout;
  char **swept; /* folders already cleared of stale temporaries */
  size_t nswept;
  char **made; /* folders this set created, outer first: removed again if empty on abort */
  size_t nmade;
  int in_place, done;
};

static cgrid_status grow(void *arr, size_t n, size_t size) {
  void **p = arr;
  void *q = realloc(*p, (n + 1) * size);
  CGRID_CHECK(q != NULL, CGRID_ERR_OUT_OF_MEMORY, "output set: out of memory");
  *p = q;
  return CGRID_SUCCESS;
}

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

cgrid_status cgrid_outset_create(cgrid_outset *os) {
  CGRID_CHECK(os != NULL, CGRID_ERR_INVALID_ARG, "output handle is NULL");
  return cgrid_calloc(1, sizeof **os, os);
}

cgrid_status cgrid_outset_destroy(cgrid_outset *os) {
  if (!os || !*os) return CGRID_SUCCESS;
  struct cgrid_outset_s *s = *os;
  if (!s->done) cgrid_outset_abort(s);
  for (size_t i = 0; i < s->nin; i++) free(s->in[i].path);
  for (size_t i = 0; i < s->nout; i++) {
    free(s->out[i].path);
    free(s->out[i].tmp);
    free(s->out[i].dir);
  }
  for (size_t i = 0; i < s->nswept; i++) free(s->swept[i]);
  for (size_t i = 0; i < s->nmade; i++) free(s->made[i]);
  free(s->made);
  free(s->in);
  free(s->out);
  free(s->swept);
  free(s);
  *os = NULL;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_allow_in_place(cgrid_outset os, int allow) {
  CGRID_CHECK(os != NULL, CGRID_ERR_INVALID_ARG, "output set is NULL");
  os->in_place = allow != 0;
  return CGRID_SUCCESS;
}

/* Input `in` and output `out` name the same file (by device and inode). */
static cgrid_status clash(const cgrid_outset os, const outset_input *in, const char *out) {
  struct stat so;
  if (os->in_place || stat(out, &so) != 0 || so.st_dev != in->dev || so.st_ino != in->ino)
    return CGRID_SUCCESS;
  return CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "output '%s' is the input file '%s'; choose another output, or allow "
                   "replacing the input (the CLI's --in-place)",
                   out, in->path);
}

/* Output f against every input. Checked when declared, again once its
 * folder exists (a spelling like "new/../x" resolves only then) and right
 * before the renames. */
static cgrid_status check_output(const cgrid_outset os, const char *out) {
  for (size_t i = 0; i < os->nin; i++) CGRID_CALL(clash(os, &os->in[i], out));
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_add_input(cgrid_outset os, const char *path) {
  CGRID_CHECK(os && path && !os->done, CGRID_ERR_INVALID_ARG, "output set or path is NULL");
  struct stat si;
  if (stat(path, &si) != 0) return CGRID_SUCCESS; /* nothing there to lose */
  CGRID_CALL(grow(&os->in, os->nin, sizeof *os->in));
  outset_input *in = &os->in[os->nin];
  in->dev = si.st_dev;
  in->ino = si.st_ino;
  CGRID_CHECK((in->path = dup_str(path)) != NULL, CGRID_ERR_OUT_OF_MEMORY, "output set");
  os->nin++;
  for (size_t i = 0; i < os->nout; i++) CGRID_CALL(clash(os, in, os->out[i].path));
  return CGRID_SUCCESS;
}

/* Same file: same folder (by identity where it exists) and name. */
static int same_target(const outset_file *a, const outset_file *b) {
  if (strcmp(a->base, b->base)) return 0;
  struct stat sa, sb;
  if (stat(a->dir, &sa) == 0 && stat(b->dir, &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  return !strcmp(a->dir, b->dir);
}

cgrid_status cgrid_outset_add(cgrid_outset os, const char *path) {
  CGRID_CHECK(os && path && !os->done, CGRID_ERR_INVALID_ARG, "output set or path is NULL");
  const char *slash = strrchr(path, '/');
  const char *base = slash ? slash + 1 : path;
  CGRID_CHECK(*base && strcmp(base, ".") && strcmp(base, "..") && strlen(path) < 4000,
              CGRID_ERR_INVALID_ARG, "output '%s' is not a file name", path);
  struct stat st;
  CGRID_CHECK(stat(path, &st) != 0 || !S_ISDIR(st.st_mode), CGRID_ERR_INVALID_ARG,
              "output '%s' is a folder", path);
  CGRID_CALL(grow(&os->out, os->nout, sizeof *os->out));
  outset_file *f = &os->out[os->nout];
  memset(f, 0, sizeof *f);
  f->path = dup_str(path);
  f->dir = slash == path ? dup_str("/")
           : slash       ? strndup(path, (size_t)(slash - path))
                         : dup_str(".");
  if (!f->path || !f->dir) {
    free(f->path);
    free(f->dir);
    return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "output set");
  }
  f->base = f->path + (base - path);
  if (stat(f->dir, &st) == 0 && !S_ISDIR(st.st_mode)) {
    free(f->path);
    free(f->dir);
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "output folder of '%s' is not a folder", path);
  }
  os->nout++;
  for (size_t i = 0; i + 1 < os->nout; i++)
    if (same_target(&os->out[i], f)) {
      os->nout--;
      free(f->path);
      free(f->dir);
      return CGRID_ERR(CGRID_ERR_DUPLICATE, "outputs '%s' and '%s' are the same file",
                       os->out[i].path, path);
    }
  return check_output(os, path);
}

/* Start of process pid in seconds since the epoch (Linux /proc), 0 if
 * unknown. The boot time has one-second resolution: the value is at most
 * 1 s early, never late. */
static double process_start(long pid) {
  char p[64], buf[1024];
  snprintf(p, sizeof p, "/proc/%ld/stat", pid);
  FILE *f = fopen(p, "r");
  if (!f) return 0;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  char *s = strrchr(buf, ')'); /* the command name may hold spaces */
  unsigned long long ticks = 0;
  if (!s || sscanf(s + 2,
                   "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %*u %*u %*d %*d %*d %*d "
                   "%*d %*d %llu",
                   &ticks) != 1)
    return 0;
  f = fopen("/proc/stat", "r");
  if (!f) return 0;
  unsigned long long btime = 0;
  while (fgets(buf, sizeof buf, f))
    if (sscanf(buf, "btime %llu", &btime) == 1) break;
  fclose(f);
  return btime ? (double)btime + (double)ticks / (double)sysconf(_SC_CLK_TCK) : 0;
}

/* A temporary ".cgrid-tmp.<pid>.<name>" is stale when no process <pid> runs,
 * or the one that runs started after the file was last written (the pid was
 * reused): a live writer's files are never touched. */
static int stale_temp(int dfd, const char *name) {
  char *end;
  long pid = strtol(name + strlen(OUTSET_PREFIX), &end, 10);
  struct stat st;
  if (pid <= 0 || *end != '.' || fstatat(dfd, name, &st, AT_SYMLINK_NOFOLLOW) != 0 ||
      !S_ISREG(st.st_mode))
    return 0;
  if (kill((pid_t)pid, 0) != 0 && errno == ESRCH) return 1;
  double start = process_start(pid);
  return start > 0 && (double)st.st_mtim.tv_sec + 1e-9 * st.st_mtim.tv_nsec < start;
}

static void sweep(const char *dir) {
  int dfd = open(dir, O_RDONLY | O_DIRECTORY);
  DIR *d = dfd >= 0 ? fdopendir(dfd) : NULL;
  if (!d) {
    if (dfd >= 0) close(dfd);
    return;
  }
  struct dirent *e;
  while ((e = readdir(d)))
    if (!strncmp(e->d_name, OUTSET_PREFIX, strlen(OUTSET_PREFIX)) && stale_temp(dfd, e->d_name)) {
      if (unlinkat(dfd, e->d_name, 0) == 0) cgrid_debug("removed stale %s/%s", dir, e->d_name);
    }
  closedir(d);
}

/* Every folder on the way to dir that does not exist yet (cgrid_make_folder
 * is about to create it), outer first. */
static cgrid_status note_missing(cgrid_outset os, const char *dir) {
  char buf[4096];
  snprintf(buf, sizeof buf, "%s", dir);
  size_t len = strlen(buf);
  for (size_t i = 1; i <= len; i++) {
    if (buf[i] != '/' && buf[i] != '\0') continue;
    char c = buf[i];
    buf[i] = '\0';
    struct stat st;
    if (stat(buf, &st) != 0 && errno == ENOENT) {
      CGRID_CALL(grow(&os->made, os->nmade, sizeof *os->made));
      CGRID_CHECK((os->made[os->nmade] = dup_str(buf)) != NULL, CGRID_ERR_OUT_OF_MEMORY,
                  "output set");
      os->nmade++;
    }
    buf[i] = c;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_temp(cgrid_outset os, const char *path, const char **tmp) {
  CGRID_CHECK(os && path && tmp && !os->done, CGRID_ERR_INVALID_ARG,
              "output set, path or result is NULL");
  outset_file *f = NULL;
  for (size_t i = 0; i < os->nout && !f; i++)
    if (!strcmp(os->out[i].path, path)) f = &os->out[i];
  CGRID_CHECK(f != NULL, CGRID_ERR_STATE, "output '%s' was not declared (cgrid_outset_add)", path);
  if (!f->tmp) {
    size_t k = 0;
    while (k < os->nswept && strcmp(os->swept[k], f->dir)) k++;
    if (k == os->nswept) { /* first file in this folder */
      CGRID_CALL(note_missing(os, f->dir));
      CGRID_CALL(cgrid_make_folder(f->dir));
      sweep(f->dir);
      CGRID_CALL(grow(&os->swept, os->nswept, sizeof *os->swept));
      CGRID_CHECK((os->swept[os->nswept] = dup_str(f->dir)) != NULL, CGRID_ERR_OUT_OF_MEMORY,
                  "output set");
      os->nswept++;
    }
    CGRID_CALL(check_output(os, f->path));
    size_t n = strlen(path) + 64;
    CGRID_CHECK((f->tmp = malloc(n)) != NULL, CGRID_ERR_OUT_OF_MEMORY, "output set");
    snprintf(f->tmp, n, "%.*s%s%ld.%s", (int)(f->base - f->path), f->path, OUTSET_PREFIX,
             (long)getpid(), f->base);
  }
  *tmp = f->tmp;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_abort(cgrid_outset os) {
  CGRID_CHECK(os != NULL, CGRID_ERR_INVALID_ARG, "output set is NULL");
  for (size_t i = 0; i < os->nout; i++)
    if (os->out[i].tmp) unlink(os->out[i].tmp);
  for (size_t i = os->nmade; i-- > 0;) rmdir(os->made[i]); /* only if left empty */
  os->done = 1;
  return CGRID_SUCCESS;
}

static int by_identity(const void *a, const void *b) {
  const struct stat *x = a, *y = b;
  if (x->st_dev != y->st_dev) return x->st_dev < y->st_dev ? -1 : 1;
  return (x->st_ino > y->st_ino) - (x->st_ino < y->st_ino);
}

/* Open (and flock) each folder of the set once, in one global order, so
 * that concurrent commits to the same folders rename one set after the
 * other and never deadlock. */
static cgrid_status lock_folders(cgrid_outset os, int *fds, size_t *nfd) {
  struct stat *ids = calloc(os->nout ? os->nout : 1, sizeof *ids);
  CGRID_CHECK(ids != NULL, CGRID_ERR_OUT_OF_MEMORY, "output set");
  size_t n = 0;
  for (size_t i = 0; i < os->nout; i++) {
    struct stat st;
    if (stat(os->out[i].dir, &st) != 0) continue;
    size_t k = 0;
    while (k < n && by_identity(&ids[k], &st)) k++;
    if (k == n) ids[n++] = st;
  }
  qsort(ids, n, sizeof *ids, by_identity);
  *nfd = 0;
  for (size_t k = 0; k < n; k++)
    for (size_t i = 0; i < os->nout; i++) {
      struct stat st;
      if (stat(os->out[i].dir, &st) != 0 || by_identity(&st, &ids[k])) continue;
      int fd = open(os->out[i].dir, O_RDONLY | O_DIRECTORY);
      if (fd >= 0) {
        flock(fd, LOCK_EX);
        fds[(*nfd)++] = fd;
      }
      break;
    }
  free(ids);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_commit(cgrid_outset os) {
  CGRID_CHECK(os && !os->done, CGRID_ERR_STATE, "output set is NULL or already finished");
  cgrid_status st = CGRID_SUCCESS;
  for (size_t i = 0; i < os->nout && !st; i++) { /* every file whole on disk first */
    outset_file *f = &os->out[i];
    int fd = f->tmp ? open(f->tmp, O_RDONLY) : -1;
    if (!f->tmp)
      st = CGRID_ERR(CGRID_ERR_STATE, "output '%s' was declared but not written", f->path);
    else if (fd < 0 || fsync(fd) != 0)
      st = CGRID_ERR(CGRID_ERR_WRITE, "'%s' (the temporary of '%s'): %s", f->tmp, f->path,
                     strerror(errno));
    if (fd >= 0) close(fd);
  }
  for (size_t i = 0; i < os->nout && !st; i++) st = check_output(os, os->out[i].path);
  if (st) {
    cgrid_outset_abort(os);
    return st;
  }
  int *fds = calloc(os->nout ? os->nout : 1, sizeof *fds);
  size_t nfd = 0;
  if (!fds) st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "output set");
  if (!st) st = lock_folders(os, fds, &nfd);
  /* the rename window: a kill in this loop leaves files 0..i-1 new, the rest old */
  for (size_t i = 0; i < os->nout && !st; i++)
    if (rename(os->out[i].tmp, os->out[i].path) != 0)
      st = CGRID_ERR(CGRID_ERR_WRITE,
                     "cannot rename '%s' to '%s' (%zu of %zu outputs already "
                     "replaced): %s",
                     os->out[i].tmp, os->out[i].path, i, os->nout, strerror(errno));
    else {
      free(os->out[i].tmp);
      os->out[i].tmp = NULL;
    }
  for (size_t k = 0; k < nfd; k++) { /* the renames themselves durable */
    if (!st && fsync(fds[k]) != 0) cgrid_debug("fsync of an output folder: %s", strerror(errno));
    close(fds[k]); /* releases the lock */
  }
  free(fds);
  if (st) cgrid_outset_abort(os);
  os->done = 1;
  return st;
}

cgrid_status cgrid_outset_num(cgrid_outset os, size_t *n) {
  CGRID_CHECK(os && n, CGRID_ERR_INVALID_ARG, "output set or result is NULL");
  *n = os->nout;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_outset_path(cgrid_outset os, size_t i, const char **path) {
  CGRID_CHECK(os && path && i < os->nout, CGRID_ERR_INVALID_ARG, "output %zu of %zu", i,
              os ? os->nout : 0);
  *path = os->out[i].path;
  return CGRID_SUCCESS;
}
