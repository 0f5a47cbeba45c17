// Opmask (k1-k7) preservation under preemption, signals and syscalls, AVX-512.
// Each thread puts known 64-bit values in k1..k7, then works on zmm registers (the mode
// chooses which) and checks that k1..k7 still hold them. The C code is compiled without
// AVX-512, so only the inline asm touches k and zmm registers.
#define _GNU_SOURCE
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sched.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

static volatile int stop = 0;
static long long bad_total = 0, checks_total = 0;
static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static volatile long long signals = 0;

static void on_alarm(int s) { (void) s; signals++; }

struct arg { int id, mode; };

static inline void set_k(const uint64_t *v) {
    __asm__ volatile(
        "kmovq 0(%0), %%k1\n kmovq 8(%0), %%k2\n kmovq 16(%0), %%k3\n kmovq 24(%0), %%k4\n"
        "kmovq 32(%0), %%k5\n kmovq 40(%0), %%k6\n kmovq 48(%0), %%k7\n"
        :: "r"(v) : "memory");
}
static inline void get_k(uint64_t *v) {
    __asm__ volatile(
        "kmovq %%k1, 0(%0)\n kmovq %%k2, 8(%0)\n kmovq %%k3, 16(%0)\n kmovq %%k4, 24(%0)\n"
        "kmovq %%k5, 32(%0)\n kmovq %%k6, 40(%0)\n kmovq %%k7, 48(%0)\n"
        :: "r"(v) : "memory");
}

// mode 0: zmm0-31 busy; mode 1: zmm0-15 only (Hi16_ZMM left in its init state);
// mode 2: ymm0-15 only (ZMM_Hi256 and Hi16_ZMM untouched after a vzeroupper);
// mode 3: mode 0 plus a syscall every iteration
static void work(int mode, float *buf, long n) {
    for (long i = 0; i < n; i++) {
        if (mode == 0 || mode == 3)
            __asm__ volatile(
                "vmovups (%0), %%zmm0\n vaddps %%zmm0, %%zmm0, %%zmm1\n vmulps %%zmm1, %%zmm0, %%zmm17\n"
                "vaddps %%zmm17, %%zmm1, %%zmm31\n vmovups %%zmm31, 64(%0)\n vmovups %%zmm17, 128(%0)\n"
                :: "r"(buf) : "memory", "xmm0", "xmm1");
        else if (mode == 1)
            __asm__ volatile(
                "vmovups (%0), %%zmm0\n vaddps %%zmm0, %%zmm0, %%zmm1\n vmulps %%zmm1, %%zmm0, %%zmm7\n"
                "vaddps %%zmm7, %%zmm1, %%zmm15\n vmovups %%zmm15, 64(%0)\n"
                :: "r"(buf) : "memory", "xmm0", "xmm1", "xmm7", "xmm15");
        else
            __asm__ volatile(
                "vmovups (%0), %%ymm0\n vaddps %%ymm0, %%ymm0, %%ymm1\n vmovups %%ymm1, 64(%0)\n vzeroupper\n"
                :: "r"(buf) : "memory", "xmm0", "xmm1");
    }
    if (mode == 3) sched_yield();
}

static void *run(void *p) {
    struct arg *a = p;
    float *buf = aligned_alloc(64, 4096);
    for (int i = 0; i < 1024; i++) buf[i] = 0.25f + i * 1e-3f;
    uint64_t want[7], got[7];
    long long bad = 0, checks = 0, it = 0;
    while (!stop) {
        for (int j = 0; j < 7; j++)
            want[j] = (it % 3 == 1) ? 0 : 0x0101010101010101ULL * (uint64_t)(j + 1) ^ ((uint64_t) a->id << 56) ^ (uint64_t) it;
        set_k(want);
        if (it % 3 == 2) __asm__ volatile("vzeroall" ::: "memory");   // vector state to its init state
        work(a->mode, buf, 2000);
        get_k(got);
        checks++;
        if (memcmp(want, got, sizeof want)) {
            bad++;
            if (bad <= 5) {
                fprintf(stderr, "thread %d mode %d iteration %lld: k changed\n", a->id, a->mode, it);
                for (int j = 0; j < 7; j++)
                    if (want[j] != got[j]) fprintf(stderr, "  k%d want %016llx got %016llx\n", j + 1,
                                                   (unsigned long long) want[j], (unsigned long long) got[j]);
            }
        }
        it++;
    }
    pthread_mutex_lock(&mu); bad_total += bad; checks_total += checks; pthread_mutex_unlock(&mu);
    return NULL;
}

int main(int argc, char **argv) {
    int threads = argc > 1 ? atoi(argv[1]) : 8, seconds = argc > 2 ? atoi(argv[2]) : 30;
    int alarm_us = argc > 3 ? atoi(argv[3]) : 1000;
    struct sigaction sa; memset(&sa, 0, sizeof sa); sa.sa_handler = on_alarm; sa.sa_flags = SA_RESTART;
    sigaction(SIGALRM, &sa, NULL);
    if (alarm_us > 0) {
        struct itimerval tv = {{0, alarm_us}, {0, alarm_us}};
        setitimer(ITIMER_REAL, &tv, NULL);
    }
    pthread_t t[256]; struct arg a[256];
    for (int i = 0; i < threads; i++) { a[i].id = i; a[i].mode = i % 4; pthread_create(&t[i], NULL, run, &a[i]); }
    struct timespec t0, now; clock_gettime(CLOCK_MONOTONIC, &t0);
    do { usleep(100000); clock_gettime(CLOCK_MONOTONIC, &now); } while (now.tv_sec - t0.tv_sec < seconds);
    stop = 1;
    for (int i = 0; i < threads; i++) pthread_join(t[i], NULL);
    printf("threads %d, %d s, signals %lld: %lld checks, %lld with k1-k7 changed\n",
           threads, seconds, signals, checks_total, bad_total);
    return bad_total != 0;
}
