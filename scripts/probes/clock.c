/* Core clock probe: four dependent integer adds per iteration retire at one
 * per cycle, so adds per second is the clock the core runs at (KVM shows
 * only the nominal frequency in /proc/cpuinfo).
 * gcc -O2 -o clock clock.c && ./clock */
#include <stdio.h>
#include <time.h>
int main(void) {
    struct timespec a, b;
    unsigned long x = 1, n = 2000000000UL;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (unsigned long i = 0; i < n; i++)
        __asm__ volatile("add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0" : "+r"(x));
    clock_gettime(CLOCK_MONOTONIC, &b);
    double t = (b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) * 1e-9;
    printf("%.3f s, %.3f GHz (4 dependent adds per iteration)\n", t, 4.0 * n / t / 1e9);
    return x == 0;
}
