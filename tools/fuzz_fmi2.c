/* fuzz_fmi2.c: random FMI 2.0 call sequences against one FMU binary (tools/sanitizer_fuzz.py
 * builds both FMUs and this host with -fsanitize=address,undefined and runs it).
 *
 *   fuzz_fmi2 BINARY.so CALLS SEED
 *
 * Random functions with random arguments -- value references of every variable of the
 * model's table and unknown ones, values from NaN and infinities to 1e308, wrong and
 * overflowing times, NULL pointers, stale and foreign FMU states, serialized states with
 * bit flips, truncations and edits resealed with a correct checksum -- in random order,
 * recovering from the Error state by fmi2Reset or fmi2SetFMUstate most of the time so that
 * every state is visited. After every call it checks: the status is OK, Warning, Discard or
 * Error; every Discard and Error came with a logger message of that status during the call;
 * and after every fmi2DoStep: fmi2LastSuccessfulTime is finite and every output finite. Prints the counts and exits 1 on the first violation (a sanitizer report aborts).
 *
 *   fuzz_fmi2 BINARY.so CALLS SEED --strict
 *
 * also holds the glue audit's strict promises (tools/glue_audit.py): every refusal of
 * fmi2ExitInitializationMode begins with the parameter or input to change ("name = ..."); no
 * fmi2DoStep is refused for a reason other than its arguments or an input (a parameter accepted
 * at initialisation never fails a step: no "model defect"); and every blob fmi2SerializeFMUstate
 * writes is accepted by fmi2DeSerializeFMUstate (unless it holds a non-finite input, which the
 * next step refuses; docs/fmu-state.md, V1). */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define MAX_STATES 16
#define MAX_BLOBS 8

static int last_status = -1; /* status of the last logger message */
static long messages;
static char last_text[1024]; /* the last logger message */

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list ap;
    (void)env; (void)name; (void)category;
    va_start(ap, message);
    vsnprintf(last_text, sizeof last_text, message, ap);
    va_end(ap);
    last_status = (int)status;
    ++messages;
}

/* Whether text begins with the name of a parameter or input of m, followed by " = " (an
 * array element "p[3] = " too). */
static int names_a_setting(const ModelInterface *m, const char *text)
{
    size_t k;
    for (k = 0; k < m->n_variables; k++) {
        const ModelVariable *v = &m->variables[k];
        size_t n = strlen(v->name);
        if ((v->causality == MV_PARAMETER || v->causality == MV_INPUT) && strncmp(text, v->name, n) == 0 &&
            strncmp(text + n, " = ", 3) == 0)
            return 1;
    }
    return 0;
}

/* The strict checks of a refusal of fn (message last_text): NULL or the promise broken. */
static const char *strict_problem(const ModelInterface *m, const char *fn)
{
    const char *text = strstr(last_text, ": ");
    const char *model = strstr(last_text, "refused, state unchanged: ");
    if (strstr(last_text, "illegal call sequence") || !text) return NULL;
    if (strcmp(fn, "fmi2ExitInitializationMode") == 0 && !names_a_setting(m, text + 2))
        return "an initialisation refusal that does not begin with the parameter or input to change";
    if (strcmp(fn, "fmi2DoStep") == 0 &&
        (strstr(last_text, "model defect") || (model && !names_a_setting(m, model + 26))))
        return "a deferred refusal: a step failed for a reason other than its arguments or an input";
    return NULL;
}

static uint64_t rng_state;
static uint64_t next_u64(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static unsigned pick(unsigned n) { return (unsigned)(next_u64() % n); }
static double chance(void) { return (double)(next_u64() >> 11) / 9007199254740992.0; }

static const double SPECIAL[] = {0.0, 1.0, -1.0, 2.5, 5.0, -6.0, 0.1, 1e-12, 1e300, 1e308, -1e308, 1e13,
                                 5e-324, 0.03553, 3.6177};

static double random_real(void)
{
    double r = chance();
    if (r < 0.05) return NAN;
    if (r < 0.08) return r < 0.065 ? INFINITY : -INFINITY;
    if (r < 0.6) return SPECIAL[pick(sizeof SPECIAL / sizeof SPECIAL[0])];
    return (chance() - 0.5) * 20.0;
}

static void *sym(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "fuzz_fmi2: %s not exported\n", name);
        exit(2);
    }
    return p;
}
#define FN(name) name##TYPE *name = (name##TYPE *)sym(lib, #name)

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 0x100000001b3ULL; }
    return h;
}

static long calls, violations, discards, errors, steps_ok, deserialized_ok, restored_ok, own_blobs_ok;
static int strict;
static const ModelInterface *model_of_lib;

static void fail(const char *what, long call)
{
    fprintf(stderr, "fuzz_fmi2: violation at call %ld: %s\n", call, what);
    ++violations;
    exit(1);
}

/* Checks the status of one call and that a Discard or Error was explained. */
static fmi2Status checked(fmi2Status st, long before, const char *fn)
{
    ++calls;
    if (st != fmi2OK && st != fmi2Warning && st != fmi2Discard && st != fmi2Error) fail(fn, calls);
    if (st == fmi2Discard || st == fmi2Error) {
        if (messages == before || last_status != (int)st) {
            fprintf(stderr, "fuzz_fmi2: %s returned %d without a logger message of that status\n", fn, (int)st);
            fail("unexplained status", calls);
        }
        if (st == fmi2Error) ++errors; else ++discards;
        if (strict && st == fmi2Error) {
            const char *problem = strict_problem(model_of_lib, fn);
            if (problem) {
                fprintf(stderr, "fuzz_fmi2: %s: %s\n", problem, last_text);
                fail("strict mode", calls);
            }
        }
    }
    return st;
}
#define CALL(fn, ...) checked(fn(__VA_ARGS__), messages, #fn)

/* Whether a serialized state holds a non-finite Real input (its model data start at byte 80). */
static int nonfinite_input(const ModelInterface *m, const unsigned char *blob)
{
    size_t k;
    for (k = 0; k < m->n_variables; k++) {
        const ModelVariable *v = &m->variables[k];
        double x;
        if (v->type != MV_REAL || v->causality != MV_INPUT) continue;
        memcpy(&x, blob + 80 + v->offset, sizeof x);
        if (!isfinite(x)) return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    void *lib;
    const ModelInterface *m;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2FMUstate live[MAX_STATES], stale[MAX_STATES];
    unsigned char *blobs[MAX_BLOBS];
    size_t blob_size[MAX_BLOBS];
    int n_live = 0, n_stale = 0, n_blobs = 0, i;
    long n_calls;
    double t = 0.0;
    fmi2ValueReference reals[256], ints[64], bools[64], outputs[128];
    size_t n_reals = 0, n_ints = 0, n_bools = 0, n_outputs = 0, k;
    if (argc < 4) {
        fprintf(stderr, "usage: fuzz_fmi2 BINARY.so CALLS SEED [--strict]\n");
        return 2;
    }
    n_calls = atol(argv[2]);
    strict = argc > 4 && strcmp(argv[4], "--strict") == 0;
    rng_state = strtoull(argv[3], NULL, 10);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fuzz_fmi2: %s\n", dlerror());
        return 2;
    }
    {
        const ModelInterface *(*model)(void) = (const ModelInterface *(*)(void))sym(lib, "aspifmu_model");
        m = model();
        model_of_lib = m;
    }
    for (k = 0; k < m->n_variables; k++) {
        const ModelVariable *v = &m->variables[k];
        if (v->type == MV_REAL && n_reals < 250) reals[n_reals++] = v->vr;
        if (v->type == MV_INTEGER && n_ints < 60) ints[n_ints++] = v->vr;
        if (v->type == MV_BOOLEAN && n_bools < 60) bools[n_bools++] = v->vr;
        if (v->type == MV_REAL && v->causality == MV_OUTPUT && n_outputs < 128) outputs[n_outputs++] = v->vr;
    }
    reals[n_reals++] = 9999; ints[n_ints++] = 777; bools[n_bools++] = 99; /* unknown ones */
    {
        FN(fmi2Instantiate); FN(fmi2FreeInstance); FN(fmi2SetupExperiment); FN(fmi2EnterInitializationMode);
        FN(fmi2ExitInitializationMode); FN(fmi2Terminate); FN(fmi2Reset); FN(fmi2SetReal); FN(fmi2GetReal);
        FN(fmi2SetInteger); FN(fmi2GetInteger); FN(fmi2SetBoolean); FN(fmi2GetBoolean); FN(fmi2DoStep);
        FN(fmi2GetFMUstate); FN(fmi2SetFMUstate); FN(fmi2FreeFMUstate); FN(fmi2SerializedFMUstateSize);
        FN(fmi2SerializeFMUstate); FN(fmi2DeSerializeFMUstate); FN(fmi2GetStatus); FN(fmi2GetRealStatus);
        FN(fmi2GetIntegerStatus); FN(fmi2GetBooleanStatus); FN(fmi2GetStringStatus); FN(fmi2SetDebugLogging);
        FN(fmi2CancelStep); FN(fmi2GetString); FN(fmi2SetString); FN(fmi2SetRealInputDerivatives);
        FN(fmi2GetRealOutputDerivatives); FN(fmi2GetDirectionalDerivative);
        c = fmi2Instantiate("fuzz", fmi2CoSimulation, m->guid, "", &cb, fmi2False, fmi2False);
        if (!c) return 2;
        while (calls < n_calls) {
            fmi2Status st = fmi2OK;
            unsigned op = pick(24);
            if (op == 0) {
                st = CALL(fmi2SetupExperiment, c, fmi2False, 0.0, chance() < 0.9 ? 0.0 : random_real(), chance() < 0.3,
                          chance() < 0.5 ? 10.0 : random_real());
            } else if (op == 1) {
                st = CALL(fmi2EnterInitializationMode, c);
            } else if (op == 2) {
                st = CALL(fmi2ExitInitializationMode, c);
                if (st == fmi2OK) t = 0.0;
            } else if (op <= 7) {
                double h = chance() < 0.8 ? 1e-3 : random_real();
                double tt = chance() < 0.9 ? t : (chance() < 0.5 ? t + random_real() : random_real());
                st = CALL(fmi2DoStep, c, tt, h, fmi2True);
                if (st == fmi2OK || st == fmi2Warning) { t = tt + h; ++steps_ok; }
            } else if (op <= 9) {
                size_t n = 1 + pick(4), j;
                fmi2ValueReference vr[4];
                fmi2Real val[4];
                for (j = 0; j < n; j++) { vr[j] = reals[pick((unsigned)n_reals)]; val[j] = random_real(); }
                st = CALL(fmi2SetReal, c, chance() < 0.02 ? NULL : vr, n, val);
            } else if (op == 10) {
                fmi2ValueReference vr = ints[pick((unsigned)n_ints)];
                static const fmi2Integer choices[] = {0, 1, 2, 3, 8, 9, 16, 17, -1, 2147483647, -2147483647 - 1};
                fmi2Integer val = choices[pick(sizeof choices / sizeof choices[0])];
                st = CALL(fmi2SetInteger, c, &vr, 1, &val);
            } else if (op == 11) {
                fmi2ValueReference vr = bools[pick((unsigned)n_bools)];
                fmi2Boolean val = (fmi2Boolean)pick(3);
                st = chance() < 0.5 ? CALL(fmi2SetBoolean, c, &vr, 1, &val) : CALL(fmi2GetBoolean, c, &vr, 1, &val);
            } else if (op == 12) {
                size_t n = 1 + pick(4), j;
                fmi2ValueReference vr[4];
                fmi2Real val[4];
                fmi2Integer iv;
                for (j = 0; j < n; j++) vr[j] = reals[pick((unsigned)n_reals)];
                st = CALL(fmi2GetReal, c, vr, n, chance() < 0.02 ? NULL : val);
                if (n_ints) CALL(fmi2GetInteger, c, &ints[pick((unsigned)n_ints)], 1, &iv);
            } else if (op == 13) {
                st = CALL(fmi2Terminate, c);
            } else if (op == 14) {
                fmi2FMUstate s = NULL;
                if (n_live < MAX_STATES) {
                    st = CALL(fmi2GetFMUstate, c, &s);
                    if (st == fmi2OK) live[n_live++] = s;
                } else {
                    st = CALL(fmi2GetFMUstate, c, &live[pick((unsigned)n_live)]); /* overwrite in place */
                }
            } else if (op == 15 && (n_live || n_stale)) {
                unsigned j = pick((unsigned)(n_live + n_stale));
                st = CALL(fmi2SetFMUstate, c, j < (unsigned)n_live ? live[j] : stale[j - n_live]);
                if (st == fmi2OK) ++restored_ok;
            } else if (op == 16 && n_live) {
                unsigned j = pick((unsigned)n_live);
                fmi2FMUstate s = live[j];
                live[j] = live[--n_live];
                if (n_stale < MAX_STATES) stale[n_stale++] = s;
                st = CALL(fmi2FreeFMUstate, c, &s);
                if (chance() < 0.3 && n_stale) {
                    fmi2FMUstate again = stale[pick((unsigned)n_stale)];
                    CALL(fmi2FreeFMUstate, c, &again); /* double free: refused */
                }
            } else if (op == 17 && (n_live || n_stale)) {
                unsigned j = pick((unsigned)(n_live + n_stale));
                fmi2FMUstate s = j < (unsigned)n_live ? live[j] : stale[j - n_live];
                size_t size = 0;
                st = CALL(fmi2SerializedFMUstateSize, c, s, &size);
                if (st == fmi2OK) {
                    unsigned char *buf = malloc(size);
                    size_t given = chance() < 0.05 ? size - 1 : size;
                    st = CALL(fmi2SerializeFMUstate, c, s, (fmi2Byte *)buf, given);
                    if (strict && st == fmi2OK && !nonfinite_input(m, buf)) { /* its own blob is accepted */
                        fmi2FMUstate back = NULL;
                        if (CALL(fmi2DeSerializeFMUstate, c, (const fmi2Byte *)buf, size, &back) != fmi2OK) {
                            fprintf(stderr, "fuzz_fmi2: own blob refused: %s\n", last_text);
                            fail("strict mode: the FMU refused a blob it serialized", calls);
                        }
                        ++own_blobs_ok;
                        CALL(fmi2FreeFMUstate, c, &back);
                    }
                    if (st == fmi2OK && n_blobs < MAX_BLOBS) {
                        blobs[n_blobs] = buf;
                        blob_size[n_blobs++] = size;
                    } else if (st == fmi2OK) { /* replace a random one */
                        unsigned r = pick(MAX_BLOBS);
                        free(blobs[r]);
                        blobs[r] = buf;
                        blob_size[r] = size;
                    } else {
                        free(buf);
                    }
                }
            } else if (op == 18 && n_blobs) {
                unsigned j = pick((unsigned)n_blobs);
                size_t size = blob_size[j], e;
                unsigned char *b = malloc(size + 1);
                fmi2FMUstate s = NULL;
                memcpy(b, blobs[j], size);
                for (e = pick(4); e > 0; e--) {
                    size_t at = pick((unsigned)size);
                    if (chance() < 0.5) b[at] ^= (unsigned char)(1u << pick(8));
                    else {
                        size_t a8 = at & ~(size_t)7;
                        double d = random_real();
                        if (a8 + 8 <= size) memcpy(b + a8, &d, 8);
                    }
                }
                if (chance() < 0.6 && size >= 16) { /* reseal: a crafted, not an accidental, edit */
                    uint64_t h = fnv1a(b, size - 8);
                    for (e = 0; e < 8; e++) b[size - 8 + e] = (unsigned char)(h >> (8 * e));
                }
                if (chance() < 0.1) size = pick((unsigned)size + 2);
                if (n_live < MAX_STATES) {
                    st = CALL(fmi2DeSerializeFMUstate, c, (const fmi2Byte *)b, size, &s);
                    if (st == fmi2OK) { live[n_live++] = s; ++deserialized_ok; }
                }
                free(b);
            } else if (op == 19) {
                fmi2Status sv; fmi2Real rv; fmi2Integer iv; fmi2Boolean bv; fmi2String sv2;
                int kind = (int)pick(6);
                switch (pick(5)) {
                case 0: st = CALL(fmi2GetStatus, c, (fmi2StatusKind)kind, chance() < 0.05 ? NULL : &sv); break;
                case 1: st = CALL(fmi2GetRealStatus, c, (fmi2StatusKind)kind, &rv); break;
                case 2: st = CALL(fmi2GetIntegerStatus, c, (fmi2StatusKind)kind, &iv); break;
                case 3: st = CALL(fmi2GetBooleanStatus, c, (fmi2StatusKind)kind, &bv); break;
                default: st = CALL(fmi2GetStringStatus, c, (fmi2StatusKind)kind, &sv2); break;
                }
            } else if (op == 20) {
                static const char *cats[] = {"logAll", "logEvents", "logStatusWarning", "logStatusError", "logNonsense"};
                fmi2String cat = cats[pick(5)];
                st = CALL(fmi2SetDebugLogging, c, (fmi2Boolean)pick(2), pick(2), &cat);
            } else if (op == 21) {
                fmi2ValueReference vr = 0;
                fmi2Integer order = 1;
                fmi2Real val = 1.0, out = 0.0;
                fmi2String s = "x";
                switch (pick(6)) {
                case 0: st = CALL(fmi2CancelStep, c); break;
                case 1: st = CALL(fmi2GetString, c, &vr, 1, &s); break;
                case 2: st = CALL(fmi2SetString, c, &vr, 1, &s); break;
                case 3: st = CALL(fmi2SetRealInputDerivatives, c, &vr, 1, &order, &val); break;
                case 4: st = CALL(fmi2GetRealOutputDerivatives, c, &vr, 1, &order, &out); break;
                default: st = CALL(fmi2GetDirectionalDerivative, c, &vr, 1, &vr, 1, &val, &out); break;
                }
            } else if (op == 22) {
                st = CALL(fmi2Reset, c);
            }
            if (st == fmi2Error && chance() < 0.9) { /* recover, mostly */
                if (n_live && chance() < 0.5) {
                    CALL(fmi2SetFMUstate, c, live[pick((unsigned)n_live)]);
                } else {
                    CALL(fmi2Reset, c);
                    if (chance() < 0.8) {
                        CALL(fmi2SetupExperiment, c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
                        CALL(fmi2EnterInitializationMode, c);
                        if (CALL(fmi2ExitInitializationMode, c) == fmi2OK) t = 0.0;
                    }
                }
            }
            if (op >= 3 && op <= 7) { /* after a step (StepComplete or Error: status calls allowed):
                                        * a finite last successful time, finite outputs */
                fmi2Real lst;
                long before = messages;
                fmi2Status s2 = fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &lst);
                if (s2 == fmi2OK) {
                    if (!isfinite(lst)) fail("fmi2LastSuccessfulTime is not finite", calls);
                    t = chance() < 0.98 ? lst : t;
                    if (n_outputs) {
                        fmi2Real out[128];
                        if (fmi2GetReal(c, outputs, n_outputs, out) == fmi2OK)
                            for (k = 0; k < n_outputs; k++)
                                if (!isfinite(out[k])) fail("an output is not finite", calls);
                    }
                } else if (s2 == fmi2Error && messages == before) {
                    fail("fmi2GetRealStatus failed without a message", calls);
                }
            }
        }
        for (i = 0; i < n_blobs; i++) free(blobs[i]);
        fmi2FreeInstance(c); /* frees the live FMU states too */
    }
    printf("calls %ld steps_ok %ld deserialized_ok %ld restored_ok %ld errors %ld discards %ld own_blobs_ok %ld "
           "violations %ld\n", calls, steps_ok, deserialized_ok, restored_ok, errors, discards, own_blobs_ok,
           violations);
    dlclose(lib);
    return violations ? 1 : 0;
}
