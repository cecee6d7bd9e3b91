/* The library pins PoCL's worker threads (POCL_AFFINITY=1) when it first
 * asks for OpenCL devices, where this process may run on CPUs 0 to n-1 and
 * the user has not set the variable; a user's setting is kept, and a
 * process confined to other CPUs (taskset -c 1) is left unpinned. */
#define _GNU_SOURCE
#include <sched.h>

#include "test_util.h"

int main(void) {
  const char *before = getenv("POCL_AFFINITY");
  char saved[64] = "";
  if (before) snprintf(saved, sizeof saved, "%s", before);
  cpu_set_t set;
  T_CHECK(sched_getaffinity(0, sizeof set, &set) == 0, "sched_getaffinity failed");
  int from0 = 1;
  for (int i = 0, n = CPU_COUNT(&set); i < n; i++) from0 &= CPU_ISSET(i, &set) != 0;
  (void)cgrid_device_count();
  const char *after = getenv("POCL_AFFINITY");
  if (before)
    T_CHECK(after && !strcmp(after, saved), "the user's POCL_AFFINITY=%s became %s", saved,
            after ? after : "(unset)");
  else if (from0)
    T_CHECK(after && !strcmp(after, "1"), "POCL_AFFINITY is %s, expected 1 (CPUs 0..%d)",
            after ? after : "(unset)", CPU_COUNT(&set) - 1);
  else
    T_CHECK(!after, "POCL_AFFINITY=%s set for a process that may not run on CPU 0", after);
  printf("POCL_AFFINITY before %s, after %s, CPUs from 0: %d\n", before ? saved : "(unset)",
         after ? after : "(unset)", from0);
  return t_finish("test_runtime");
}
