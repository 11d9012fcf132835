/* A small FMI 2.0 Co-Simulation FMU that is not built by this project, for the runner's
 * tests: a first-order plant s' = a s + b q with outputs state = s and level = c s, integrated
 * exactly for an input q that is held or (with fmi2SetRealInputDerivatives) a ramp over the
 * step. Its variable names and value references differ from lti_plant's. The parameter
 * failAt makes fmi2DoStep fail (fmi2Error, logged) once a step would start at or after it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

enum { VR_STATE = 3, VR_LEVEL = 7, VR_INFLOW = 11, VR_A = 20, VR_B = 21, VR_C = 22, VR_S0 = 23,
       VR_FAIL_AT = 30, VR_STEPS = 40 };

typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    double a, b, c, s0, fail_at, s, q, dq, t;
    int steps, initialized;
} Tank;

static void defaults(Tank *m) {
    m->a = -0.5; m->b = 0.02; m->c = 1.5; m->s0 = 1.0; m->fail_at = 1e300;
    m->s = 1.0; m->q = 0.0; m->dq = 0.0; m->t = 0.0; m->steps = 0; m->initialized = 0;
}

static fmi2Status fail(Tank *m, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, fmi2Error, "logError", "%s", msg);
    return fmi2Error;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    (void)res; (void)vis; (void)log;
    if (type != fmi2CoSimulation || strcmp(guid, "{tank-0001}") != 0) return NULL;
    Tank *m = calloc(1, sizeof(Tank));
    if (!m) return NULL;
    m->cb = *cb;
    strncpy(m->name, name, sizeof m->name - 1);
    defaults(m);
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Tank *)c)->t = t0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Tank *m = c;
    m->s = m->s0;
    m->initialized = 1;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) {
    Tank *m = c;
    defaults(m);
    return fmi2OK;
}

static double *real_ref(Tank *m, fmi2ValueReference vr) {
    switch (vr) {
    case VR_INFLOW: return &m->q;
    case VR_A: return &m->a;
    case VR_B: return &m->b;
    case VR_C: return &m->c;
    case VR_S0: return &m->s0;
    case VR_FAIL_AT: return &m->fail_at;
    default: return NULL;
    }
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Tank *m = c;
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(m, vr[i]);
        if (vr[i] == VR_STATE) v[i] = m->s;
        else if (vr[i] == VR_LEVEL) v[i] = m->c * m->s;
        else if (p) v[i] = *p;
        else return fail(m, "fmi2GetReal: unknown value reference");
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Tank *m = c;
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(m, vr[i]);
        if (!p) return fail(m, "fmi2SetReal: unknown value reference");
        if (m->initialized && vr[i] != VR_INFLOW) return fail(m, "fmi2SetReal: a fixed parameter after initialization");
        *p = v[i];
        if (vr[i] == VR_INFLOW) m->dq = 0.0;
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Tank *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_STEPS) return fail(m, "fmi2GetInteger: unknown value reference");
        v[i] = m->steps;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)n; (void)v;
    return fail(c, "fmi2SetInteger: no such variable");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)n; (void)v;
    return fail(c, "fmi2GetBoolean: no such variable");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)n; (void)v;
    return fail(c, "fmi2SetBoolean: no such variable");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    Tank *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_INFLOW || order[i] != 1) return fail(m, "fmi2SetRealInputDerivatives: only d(inflow)/dt");
        m->dq = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noprior) {
    Tank *m = c;
    (void)noprior;
    if (t >= m->fail_at) return fail(m, "fmi2DoStep: failAt reached");
    /* s(t+h) = e^{ah} s + b (q (e^{ah} - 1) / a + dq (e^{ah} - 1 - a h) / a^2) */
    double e = exp(m->a * h), em1 = expm1(m->a * h);
    m->s = e * m->s + m->b * (m->q * em1 / m->a + m->dq * (em1 - m->a * h) / (m->a * m->a));
    m->q += m->dq * h;
    m->t = t + h;
    m->steps++;
    return fmi2OK;
}
