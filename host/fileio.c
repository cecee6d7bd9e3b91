/* Atomic file output: readers and crashes never see a half-written file. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cgrid_impl.h"

cgrid_status cgrid_atomic_open(cgrid_atomic_file *af, const char *path) {
  CGRID_CHECK(path && *path && strlen(path) < sizeof af->path, CGRID_ERR_INVALID_ARG,
              "output path is empty or too long");
  snprintf(af->path, sizeof af->path, "%s", path);
  snprintf(af->tmp, sizeof af->tmp, "%s.tmpXXXXXX", path);
  int fd = mkstemp(af->tmp);
  CGRID_CHECK(fd >= 0, CGRID_ERR_IO, "cannot create a temporary file beside '%s': %s", path,
              strerror(errno));
  mode_t mask = umask(0); /* mkstemp makes 0600: give the file the usual mode */
  umask(mask);
  if (fchmod(fd, 0666 & ~mask) != 0) cgrid_debug("fchmod %s: %s", af->tmp, strerror(errno));
  af->f = fdopen(fd, "wb");
  if (!af->f) {
    close(fd);
    unlink(af->tmp);
    return CGRID_ERR(CGRID_ERR_IO, "cannot open '%s': %s", af->tmp, strerror(errno));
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
  if (!ok || err) {
    unlink(af->tmp);
    if (!ok) return CGRID_SUCCESS; /* the caller reports its own error */
    return CGRID_ERR(CGRID_ERR_IO, "writing '%s' failed: %s", af->path, strerror(saved));
  }
  if (rename(af->tmp, af->path) != 0) {
    saved = errno;
    unlink(af->tmp);
    return CGRID_ERR(CGRID_ERR_IO, "cannot rename '%s' to '%s': %s", af->tmp, af->path,
                     strerror(saved));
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
  CGRID_CHECK(mkdir(buf, 0755) == 0 || errno == EEXIST, CGRID_ERR_IO,
              "cannot create folder '%s': %s", dir, strerror(errno));
  return CGRID_SUCCESS;
}
