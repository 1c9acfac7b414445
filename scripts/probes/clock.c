/* Core clock probe: four dependent 64-bit register multiplications per
 * iteration, each 3 cycles of latency on every x86-64 core since Core 2
 * and K10 (A. Fog, Instruction tables), so 3 x multiplications per second
 * is the clock the core runs at (KVM shows only the nominal frequency in
 * /proc/cpuinfo). Until session 23 it chained `add $1`, which an Intel
 * Xeon retired four a cycle (13.8 "GHz"); the register-add chain printed
 * beside it is a check (1 cycle each).
 * gcc -O2 -o clock clock.c && ./clock */
#include <stdio.h>
#include <time.h>
static double now(void) {
    struct timespec a;
    clock_gettime(CLOCK_MONOTONIC, &a);
    return a.tv_sec + a.tv_nsec * 1e-9;
}
int main(void) {
    unsigned long x = 1, y = 1, n = 250000000UL;
    double a = now();
    for (unsigned long i = 0; i < n; i++)
        __asm__ volatile("imul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0" : "+r"(x) : "r"(y));
    double t = now() - a;
    printf("%.3f s, %.3f GHz (4 dependent imul of 3 cycles per iteration)\n", t, 12.0 * n / t / 1e9);
    a = now();
    for (unsigned long i = 0; i < n; i++)
        __asm__ volatile("add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0" : "+r"(x) : "r"(y));
    t = now() - a;
    printf("%.3f s, %.3f GHz (4 dependent register adds per iteration)\n", t, 4.0 * n / t / 1e9);
    return x == 0;
}
