// The floor of a lock step of processes on this machine: one "world" and N "agent"
// processes, one barrier a tick over two futex words in shared memory, no iceoryx2, no
// maps, no messages. The world bumps a generation word and wakes every agent with one
// FUTEX_WAKE; each agent, woken, burns WORK_US microseconds of its own CPU time (the
// core's work per robot-tick, measured in one process), then counts itself done; the
// last one wakes the world. Prints lock-step ticks/s: what a swarm of N processes could
// reach if its transport, referee and world cost nothing.
//
//   cc -O2 -o /tmp/lockstep_floor docs/benchmarks/lockstep_floor.c
//   /tmp/lockstep_floor 64 3000 36      # processes, ticks, work per agent-tick in us
#define _GNU_SOURCE
#include <linux/futex.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

struct barrier {
  _Atomic uint32_t generation; // the tick the world asks for; UINT32_MAX: end
  _Atomic uint32_t left;       // agents not yet done with it
};

static long futex(_Atomic uint32_t *word, int op, uint32_t value) {
  return syscall(SYS_futex, word, op, value, NULL, NULL, 0);
}

static double seconds(clockid_t clock) {
  struct timespec t;
  clock_gettime(clock, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: %s PROCESSES TICKS WORK_US\n", argv[0]);
    return 2;
  }
  int agents = atoi(argv[1]), ticks = atoi(argv[2]);
  double work = atof(argv[3]) * 1e-6;
  if (agents < 1 || ticks < 1 || work < 0) {
    fprintf(stderr, "PROCESSES and TICKS must be positive, WORK_US not negative\n");
    return 2;
  }
  struct barrier *b = mmap(NULL, sizeof *b, PROT_READ | PROT_WRITE,
                           MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (b == MAP_FAILED) {
    perror("mmap");
    return 1;
  }
  atomic_store(&b->generation, 0);
  for (int i = 0; i < agents; i++) {
    pid_t pid = fork();
    if (pid < 0) {
      perror("fork");
      atomic_store(&b->generation, UINT32_MAX);
      futex(&b->generation, FUTEX_WAKE, INT32_MAX);
      while (wait(NULL) > 0) {}
      return 1;
    }
    if (pid == 0) {
      uint32_t seen = 0;
      for (;;) {
        uint32_t g;
        while ((g = atomic_load(&b->generation)) == seen)
          futex(&b->generation, FUTEX_WAIT, seen);
        if (g == UINT32_MAX)
          _exit(0);
        seen = g;
        double start = seconds(CLOCK_THREAD_CPUTIME_ID);
        while (seconds(CLOCK_THREAD_CPUTIME_ID) - start < work) {}
        if (atomic_fetch_sub(&b->left, 1) == 1)
          futex(&b->left, FUTEX_WAKE, 1);
      }
    }
  }
  double start = seconds(CLOCK_MONOTONIC);
  for (uint32_t k = 1; k <= (uint32_t)ticks; k++) {
    atomic_store(&b->left, agents);
    atomic_store(&b->generation, k);
    futex(&b->generation, FUTEX_WAKE, INT32_MAX);
    uint32_t left;
    while ((left = atomic_load(&b->left)) != 0)
      futex(&b->left, FUTEX_WAIT, left);
  }
  double elapsed = seconds(CLOCK_MONOTONIC) - start;
  atomic_store(&b->generation, UINT32_MAX);
  futex(&b->generation, FUTEX_WAKE, INT32_MAX);
  while (wait(NULL) > 0) {}
  printf("%d processes, %d ticks, %.0f us of work per agent-tick: %.0f ticks/s\n",
         agents, ticks, work * 1e6, ticks / elapsed);
  return 0;
}
