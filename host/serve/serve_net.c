/* The listening socket (TCP on a numeric address, or a Unix socket) and
 * small files (token, certificate, key) read at start-up. */
#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/un.h>
#include <unistd.h>

#include "serve.h"

static int unix_listen(const char *path) {
  struct sockaddr_un sa = {0};
  if (strlen(path) >= sizeof sa.sun_path) {
    fprintf(stderr, "cgrid serve: Unix socket path '%s' is too long\n", path);
    return -1;
  }
  struct stat stt;
  if (!lstat(path, &stt)) { /* a socket left by an earlier run; nothing else is removed */
    if (!S_ISSOCK(stt.st_mode)) {
      fprintf(stderr, "cgrid serve: '%s' exists and is not a socket\n", path);
      return -1;
    }
    unlink(path);
  }
  int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sa.sun_family = AF_UNIX;
  strcpy(sa.sun_path, path);
  mode_t old = umask(0177); /* the owner only */
  int rc = bind(fd, (struct sockaddr *)&sa, sizeof sa);
  umask(old);
  if (rc || listen(fd, 64)) {
    fprintf(stderr, "cgrid serve: cannot listen on '%s': %s\n", path, strerror(errno));
    close(fd);
    return -1;
  }
  return fd;
}

int serve_listen(const serve_opts *o, int *port_out) {
  if (o->unix_path) return unix_listen(o->unix_path);
  struct addrinfo hints = {0}, *res;
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
  char port[16];
  snprintf(port, sizeof port, "%d", o->port);
  int e = getaddrinfo(o->host, port, &hints, &res);
  if (e) {
    fprintf(stderr, "cgrid serve: --host '%s' is not a numeric IPv4 or IPv6 address: %s\n", o->host,
            gai_strerror(e));
    return -1;
  }
  int fd = socket(res->ai_family, SOCK_STREAM | SOCK_CLOEXEC, 0), one = 1;
  if (fd >= 0) setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (fd < 0 || bind(fd, res->ai_addr, res->ai_addrlen) || listen(fd, 64)) {
    fprintf(stderr, "cgrid serve: cannot listen on %s port %d: %s\n", o->host, o->port,
            strerror(errno));
    if (fd >= 0) close(fd);
    freeaddrinfo(res);
    return -1;
  }
  freeaddrinfo(res);
  struct sockaddr_storage ss;
  socklen_t sl = sizeof ss;
  getsockname(fd, (struct sockaddr *)&ss, &sl);
  *port_out = ntohs(ss.ss_family == AF_INET6 ? ((struct sockaddr_in6 *)&ss)->sin6_port
                                             : ((struct sockaddr_in *)&ss)->sin_port);
  return fd;
}

char *serve_read_file(const char *path, size_t max, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) {
    fprintf(stderr, "cgrid serve: cannot open '%s': %s\n", path, strerror(errno));
    return NULL;
  }
  char *b = malloc(max + 1);
  size_t n = b ? fread(b, 1, max + 1, f) : 0;
  fclose(f);
  if (!b || n > max) {
    fprintf(stderr, "cgrid serve: '%s' is larger than %zu bytes\n", path, max);
    free(b);
    return NULL;
  }
  b[n] = '\0';
  *len = n;
  return b;
}
