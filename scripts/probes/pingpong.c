/* Cache-line transfer between cores 0 and 1: two threads, pinned, hand a
 * counter back and forth 2 million times; each hand-over moves the line to
 * the other core once.
 * gcc -O2 -pthread -o pingpong pingpong.c && ./pingpong */
#define _GNU_SOURCE
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <time.h>
static _Atomic long flag __attribute__((aligned(64)));
#define N 2000000L
static void pin(int c) {
    cpu_set_t s;
    CPU_ZERO(&s);
    CPU_SET(c, &s);
    pthread_setaffinity_np(pthread_self(), sizeof s, &s);
}
static void *pong(void *arg) {
    (void)arg;
    pin(1);
    for (long i = 0; i < N; i++) {
        while (atomic_load_explicit(&flag, memory_order_acquire) != 2 * i + 1)
            ;
        atomic_store_explicit(&flag, 2 * i + 2, memory_order_release);
    }
    return 0;
}
int main(void) {
    pthread_t t;
    pthread_create(&t, 0, pong, 0);
    pin(0);
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < N; i++) {
        atomic_store_explicit(&flag, 2 * i + 1, memory_order_release);
        while (atomic_load_explicit(&flag, memory_order_acquire) != 2 * i + 2)
            ;
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    pthread_join(t, 0);
    double s = (b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) * 1e-9;
    printf("core 0 <-> core 1 round trip %.1f ns, one way %.1f ns\n", s / N * 1e9, s / N * 1e9 / 2);
    return 0;
}
