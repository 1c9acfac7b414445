/* Core clock probe: four dependent 64-bit register multiplications per
 * iteration, each 3 cycles of latency on every x86-64 core since Core 2
 * and K10 (A. Fog, Instruction tables), so 3 x multiplications per second
 * is the clock the core runs at (KVM shows only the nominal frequency in
 * /proc/cpuinfo). Until session 23 it chained `add $1`, which an Intel
 * Xeon retired four a cycle (13.8 "GHz"); the register-add chain printed
 * beside it is a check (1 cycle each). As `wetcell::bench::core_clock_ghz`,
 * the fastest of 50 short windows counts (since session 27: a window in
 * which another thread had the core only runs slower).
 * gcc -O2 -o clock clock.c && ./clock */
#include <stdio.h>
#include <time.h>
static double now(void) {
    struct timespec a;
    clock_gettime(CLOCK_MONOTONIC, &a);
    return a.tv_sec + a.tv_nsec * 1e-9;
}
static unsigned long sink;
/* The chain in a local register (a global would go through memory on
 * every iteration and add its store-to-load latency to the chain). */
static double window(int mul, unsigned long n) {
    unsigned long x = 1, y = 1;
    double a = now();
    if (mul)
        for (unsigned long i = 0; i < n; i++)
            __asm__ volatile("imul %1, %0\n\timul %1, %0\n\timul %1, %0\n\timul %1, %0" : "+r"(x) : "r"(y));
    else
        for (unsigned long i = 0; i < n; i++)
            __asm__ volatile("add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0" : "+r"(x) : "r"(y));
    double t = now() - a;
    sink += x;
    return 4.0 * n / t;
}
static double fastest(int mul) {
    double best = 0.0;
    for (int k = 0; k < 50; k++) {
        double r = window(mul, 125000UL);
        if (r > best) best = r;
    }
    return best;
}
int main(void) {
    printf("%.3f GHz (4 dependent imul of 3 cycles per iteration, fastest of 50 windows)\n", 3.0 * fastest(1) / 1e9);
    printf("%.3f GHz (4 dependent register adds per iteration, fastest of 50 windows)\n", fastest(0) / 1e9);
    return sink == 0;
}
