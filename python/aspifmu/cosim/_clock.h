/* Wall clock for the compiled stepping loop: a monotonic time in seconds, a sleep until an
 * absolute time of that clock (so that a paced run does not drift), a wait that sleeps and
 * then busy-waits the last part (a sleeping thread, and on a virtual machine an idle
 * virtual CPU, is woken up late by up to milliseconds), and the thread's timer slack
 * (Linux rounds sleeps up by it, 50 us by default). */
#ifndef ASPIFMU_CLOCK_H
#define ASPIFMU_CLOCK_H

#if defined(_WIN32)
#include <windows.h>
static double aspi_now(void)
{
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
static void aspi_sleep_until(double t)
{
    double left = t - aspi_now();
    if (left > 2e-3)
        Sleep((DWORD)((left - 1e-3) * 1e3)); /* Sleep's granularity is about 1 ms */
    while (aspi_now() < t) {
    }
}
static long aspi_set_timer_slack(long ns) { (void)ns; return -1; }
#elif defined(__APPLE__)
#include <mach/mach_time.h>
#include <time.h>
static double aspi_now(void)
{
    static mach_timebase_info_data_t tb;
    if (tb.denom == 0)
        mach_timebase_info(&tb);
    return (double)mach_absolute_time() * tb.numer / tb.denom * 1e-9;
}
static void aspi_sleep_until(double t)
{
    double left;
    while ((left = t - aspi_now()) > 0) {
        struct timespec ts;
        ts.tv_sec = (time_t)left;
        ts.tv_nsec = (long)((left - (double)ts.tv_sec) * 1e9);
        nanosleep(&ts, NULL);
    }
}
static long aspi_set_timer_slack(long ns) { (void)ns; return -1; }
#else
#include <time.h>
#include <errno.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif
static double aspi_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static void aspi_sleep_until(double t)
{
    struct timespec ts;
    ts.tv_sec = (time_t)t;
    ts.tv_nsec = (long)((t - (double)ts.tv_sec) * 1e9);
    if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec += 1;
        ts.tv_nsec -= 1000000000L;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}
/* Sets this thread's timer slack, returns the previous one (-1 where unsupported). */
static long aspi_set_timer_slack(long ns)
{
#if defined(__linux__)
    long old = (long)prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    if (ns > 0)
        prctl(PR_SET_TIMERSLACK, (unsigned long)ns, 0, 0, 0);
    return old;
#else
    (void)ns;
    return -1;
#endif
}
#endif

/* The processor's spin-wait hint (less power, and the other hyperthread runs). */
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
#define ASPI_PAUSE() __builtin_ia32_pause()
#elif defined(_MSC_VER)
#define ASPI_PAUSE() YieldProcessor()
#else
#define ASPI_PAUSE() ((void)0)
#endif

/* Until the clock reads t: asleep until t - spin, then busy-waiting. */
static void aspi_wait_until(double t, double spin)
{
    if (t - aspi_now() > spin)
        aspi_sleep_until(t - spin);
    while (aspi_now() < t)
        ASPI_PAUSE();
}

#endif
