/* Output sets (host/io/fileio.c): declared outputs appear together at commit
 * or not at all, never over a declared input, and the sweep removes only
 * the temporaries of processes that are gone. No numbers: host only. */
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

static const char *at(const char *name) {
  static char buf[4][512];
  static int k;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static void put(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) exit(1);
  fputs(text, f);
  fclose(f);
}

static int holds(const char *path, const char *text) {
  char buf[256] = "";
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return !strcmp(buf, text);
}

static int exists(const char *path) { return access(path, F_OK) == 0; }

/* A temporary of process pid with the given age in seconds. */
static void temp_of(long pid, const char *name, double age) {
  char n[128];
  snprintf(n, sizeof n, ".cgrid-tmp.%ld.%s", pid, name);
  put(at(n), "stale");
  struct timespec t[2];
  clock_gettime(CLOCK_REALTIME, &t[0]);
  t[0].tv_sec -= (time_t)age;
  t[1] = t[0];
  utimensat(AT_FDCWD, at(n), t, 0);
}

static int temp_exists(long pid, const char *name) {
  char n[128];
  snprintf(n, sizeof n, ".cgrid-tmp.%ld.%s", pid, name);
  return exists(at(n));
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-outset-%ld", (long)getpid());
  T_OK(cgrid_make_folder(dir));
  put(at("in.txt"), "input");
  put(at("a"), "old a");
  put(at("b"), "old b");
  const char *tmp;
  cgrid_outset os;

  /* commit: both new; the temporaries exist only until then */
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add_input(os, at("in.txt")));
  T_OK(cgrid_outset_add(os, at("a")));
  T_OK(cgrid_outset_add(os, at("b")));
  T_OK(cgrid_outset_temp(os, at("a"), &tmp));
  T_CHECK(strstr(tmp, "/.cgrid-tmp.") != NULL, "temporary %s", tmp);
  put(tmp, "new a");
  T_CHECK(holds(at("a"), "old a"), "a replaced before the commit");
  T_OK(cgrid_outset_temp(os, at("b"), &tmp));
  put(tmp, "new b");
  T_OK(cgrid_outset_commit(os));
  T_CHECK(holds(at("a"), "new a") && holds(at("b"), "new b"), "commit did not rename both");
  T_CHECK(!temp_exists(getpid(), "a") && !temp_exists(getpid(), "b"), "temporaries left");
  T_OK(cgrid_outset_destroy(&os));

  /* an unwritten output: the commit fails and renames nothing */
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add(os, at("a")));
  T_OK(cgrid_outset_add(os, at("b")));
  T_OK(cgrid_outset_temp(os, at("a"), &tmp));
  put(tmp, "newer a");
  T_FAILS(cgrid_outset_commit(os), CGRID_ERR_STATE, "declared but not written");
  T_CHECK(holds(at("a"), "new a"), "a failed commit renamed a");
  T_CHECK(!temp_exists(getpid(), "a"), "a failed commit left its temporary");
  T_OK(cgrid_outset_destroy(&os));

  /* destroy without commit aborts; undeclared outputs have no temporary */
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add(os, at("a")));
  T_OK(cgrid_outset_temp(os, at("a"), &tmp));
  put(tmp, "aborted");
  T_FAILS(cgrid_outset_temp(os, at("c"), &tmp), CGRID_ERR_STATE, "was not declared");
  T_OK(cgrid_outset_destroy(&os));
  T_CHECK(holds(at("a"), "new a") && !temp_exists(getpid(), "a"), "destroy did not abort");

  /* clashes: by inode, either order, through a link; duplicates; in place */
  T_CHECK(link(at("in.txt"), at("hard")) == 0, "link");
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add_input(os, at("in.txt")));
  T_FAILS(cgrid_outset_add(os, at("hard")), CGRID_ERR_INVALID_ARG, "is the input file");
  T_FAILS(cgrid_outset_add(os, at("./in.txt")), CGRID_ERR_INVALID_ARG, "in.txt");
  T_OK(cgrid_outset_add(os, at("x")));
  T_FAILS(cgrid_outset_add(os, at("./x")), CGRID_ERR_DUPLICATE, "are the same file");
  T_FAILS(cgrid_outset_add(os, at("in.txt/y")), CGRID_ERR_INVALID_ARG, "is not a folder");
  T_FAILS(cgrid_outset_add(os, dir), CGRID_ERR_INVALID_ARG, "is a folder");
  T_OK(cgrid_outset_destroy(&os));
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add(os, at("hard")));
  T_FAILS(cgrid_outset_add_input(os, at("in.txt")), CGRID_ERR_INVALID_ARG, "is the input file");
  T_OK(cgrid_outset_destroy(&os));
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_allow_in_place(os, 1));
  T_OK(cgrid_outset_add_input(os, at("in.txt")));
  T_OK(cgrid_outset_add(os, at("in.txt")));
  T_OK(cgrid_outset_temp(os, at("in.txt"), &tmp));
  put(tmp, "replaced");
  T_OK(cgrid_outset_commit(os));
  T_CHECK(holds(at("in.txt"), "replaced"), "in place");
  T_OK(cgrid_outset_destroy(&os));

  /* the sweep: a dead pid's temporary goes, so does one of this pid older
   * than this process (pid reuse); this process's fresh one and a running
   * process's fresh one stay */
  pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, NULL, 0);
  pid_t live = fork();
  if (live == 0) {
    pause();
    _exit(0);
  }
  temp_of(dead, "d", 0);
  temp_of(getpid(), "old", 3600);
  temp_of(getpid(), "fresh", 0);
  temp_of(live, "l", 0);
  temp_of(1, "init", 0); /* pid 1 runs and started long ago: a fresh file stays */
  T_OK(cgrid_outset_create(&os));
  T_OK(cgrid_outset_add(os, at("z")));
  T_OK(cgrid_outset_temp(os, at("z"), &tmp));
  T_CHECK(!temp_exists(dead, "d"), "a dead process's temporary stayed");
  T_CHECK(!temp_exists(getpid(), "old"), "a temporary older than its (reused) pid stayed");
  T_CHECK(temp_exists(getpid(), "fresh"), "this process's temporary was removed");
  T_CHECK(temp_exists(live, "l"), "a running process's temporary was removed");
  T_CHECK(temp_exists(1, "init"), "pid 1's fresh temporary was removed");
  T_OK(cgrid_outset_destroy(&os));
  kill(live, SIGKILL);
  waitpid(live, NULL, 0);

  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return t_finish("test_outset");
}
