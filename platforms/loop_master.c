/* A small FMI 2.0 Co-Simulation master in C, built for each platform the FMUs ship for
   (MinGW-w64 for Windows x64, the GNU toolchain for Linux aarch64) and run there (under Wine
   and qemu-user in the test command). It drives a controller and a plant FMU through the
   coupling loop of the native runner (cosim/src/runner.rs, semantics section 4: Gauss-Seidel,
   controller first, optionally the control handed to the plant as a ramp and the plant's
   output derivatives handed to the controller) and records the same signals, so that the
   fingerprint of python -m etsmc_tools.digest can be compared across platforms.

   loop_master PLAN OUT

   PLAN is a text file written by python/etsmc_tools/cross_master.py, one item per line
   (value references decimal, Real values as the 16 hex digits of their IEEE 754 bits):
     fmu ROLE LIBRARY GUID RESOURCE_URI      ROLE: 0 controller, 1 plant
     grid T0 H STEPS SET_STOP_TIME
     coupling DERIVATIVE CTRL_DERIVATIVES    (0 or 1 each)
     link TO_ROLE SRC_VR DST_VR              Real connection from the other FMU to TO_ROLE
     start ROLE TYPE VR VALUE                TYPE r (Real), i (Integer), b (Boolean)
     record ROLE TYPE VR                     one column per line, in order
   OUT receives the columns one after another as little-endian float64 (Integer and
   Boolean values converted), each of STEPS + 1 values. Exit status 0 when every call
   returned fmi2OK or fmi2Warning, 1 when one did not (the call and its status on stderr),
   2 for a bad plan or a library that does not load. */

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_t l, const char *name) { return (void *)GetProcAddress(l, name); }
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t l, const char *name) { return dlsym(l, name); }
#endif

#define MAX_ITEMS 512
#define MAX_TEXT 4096

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2GetIntegerTYPE *get_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2SetRealInputDerivativesTYPE *set_input_derivatives;
    fmi2GetRealOutputDerivativesTYPE *get_output_derivatives;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2Component c;
    char library[MAX_TEXT], guid[MAX_TEXT], resources[MAX_TEXT];
} Fmu;

typedef struct { int role; char type; fmi2ValueReference vr; double real; int integer; } Start;
typedef struct { int role; char type; fmi2ValueReference vr; } Column;

static const char *ROLE_NAME[2] = {"controller", "plant"};

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", instance ? instance : "?", (int)status, category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message ? message : "", args);
    va_end(args);
    fputc('\n', stderr);
}

static double from_bits(const char *hex) {
    uint64_t bits = strtoull(hex, NULL, 16);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

/* Ends the run when an FMI call returned neither fmi2OK nor fmi2Warning. */
#define CALL(role, what, expr)                                                              \
    do {                                                                                    \
        fmi2Status s_ = (expr);                                                             \
        if (s_ != fmi2OK && s_ != fmi2Warning) {                                            \
            fprintf(stderr, "loop_master: %s: %s returned status %d at step %ld\n",         \
                    ROLE_NAME[role], what, (int)s_, step);                                  \
            status = 1;                                                                     \
            goto done;                                                                      \
        }                                                                                   \
    } while (0)

static int load(Fmu *f, int role) {
    library_t l = open_library(f->library);
    if (!l) {
        fprintf(stderr, "loop_master: %s: cannot load %s\n", ROLE_NAME[role], f->library);
        return 0;
    }
#define SYM(field, name)                                                                    \
    if (!(f->field = (void *)symbol(l, name))) {                                            \
        fprintf(stderr, "loop_master: %s: %s lacks %s\n", ROLE_NAME[role], f->library, name); \
        return 0;                                                                           \
    }
    SYM(instantiate, "fmi2Instantiate")
    SYM(setup_experiment, "fmi2SetupExperiment")
    SYM(enter_initialization_mode, "fmi2EnterInitializationMode")
    SYM(exit_initialization_mode, "fmi2ExitInitializationMode")
    SYM(set_real, "fmi2SetReal")
    SYM(get_real, "fmi2GetReal")
    SYM(set_integer, "fmi2SetInteger")
    SYM(get_integer, "fmi2GetInteger")
    SYM(set_boolean, "fmi2SetBoolean")
    SYM(get_boolean, "fmi2GetBoolean")
    SYM(set_input_derivatives, "fmi2SetRealInputDerivatives")
    SYM(get_output_derivatives, "fmi2GetRealOutputDerivatives")
    SYM(do_step, "fmi2DoStep")
    SYM(terminate, "fmi2Terminate")
    SYM(free_instance, "fmi2FreeInstance")
#undef SYM
    return 1;
}

/* Real connections into one FMU: src in the other FMU, dst in this one. */
typedef struct { size_t n; fmi2ValueReference src[MAX_ITEMS], dst[MAX_ITEMS]; } Links;

int main(int argc, char **argv) {
    static Fmu fmu[2];
    static Links to[2];
    static Start start[MAX_ITEMS];
    static Column column[MAX_ITEMS];
    static char line[3 * MAX_TEXT];
    size_t n_start = 0, n_column = 0, k;
    double t0 = 0, h = 0;
    long steps = 0, step = -1, i;
    int set_stop = 1, derivative = 1, ctrl_derivatives = 0, status = 0, role;
    double *rec = NULL;
    const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    FILE *plan, *out;

    if (argc != 3) {
        fprintf(stderr, "usage: loop_master PLAN OUT\n");
        return 2;
    }
    if (!(plan = fopen(argv[1], "r"))) {
        fprintf(stderr, "loop_master: cannot read %s\n", argv[1]);
        return 2;
    }
    while (fgets(line, sizeof line, plan)) {
        char kind[16], type, value[64];
        unsigned vr, src;
        int ok = 0;
        if (sscanf(line, "%15s", kind) != 1) continue;
        if (!strcmp(kind, "fmu")) {
            ok = sscanf(line, "fmu %d", &role) == 1 && role >= 0 && role <= 1 &&
                 sscanf(line, "fmu %*d %4095s %4095s %4095s", fmu[role].library, fmu[role].guid,
                        fmu[role].resources) == 3;
        } else if (!strcmp(kind, "grid")) {
            char a[32], b[32];
            ok = sscanf(line, "grid %31s %31s %ld %d", a, b, &steps, &set_stop) == 4 && steps > 0;
            t0 = from_bits(a);
            h = from_bits(b);
        } else if (!strcmp(kind, "coupling")) {
            ok = sscanf(line, "coupling %d %d", &derivative, &ctrl_derivatives) == 2;
        } else if (!strcmp(kind, "link")) {
            ok = sscanf(line, "link %d %u %u", &role, &src, &vr) == 3 && role >= 0 && role <= 1 &&
                 to[role].n < MAX_ITEMS;
            if (ok) {
                to[role].src[to[role].n] = src;
                to[role].dst[to[role].n++] = vr;
            }
        } else if (!strcmp(kind, "start")) {
            ok = sscanf(line, "start %d %c %u %63s", &role, &type, &vr, value) == 4 &&
                 role >= 0 && role <= 1 && strchr("rib", type) && n_start < MAX_ITEMS;
            if (ok) {
                Start s = {role, type, vr, 0, 0};
                if (type == 'r') s.real = from_bits(value); else s.integer = atoi(value);
                start[n_start++] = s;
            }
        } else if (!strcmp(kind, "record")) {
            ok = sscanf(line, "record %d %c %u", &role, &type, &vr) == 3 && role >= 0 &&
                 role <= 1 && strchr("rib", type) && n_column < MAX_ITEMS;
            if (ok) {
                Column c = {role, type, vr};
                column[n_column++] = c;
            }
        }
        if (!ok) {
            fprintf(stderr, "loop_master: %s: bad line: %s", argv[1], line);
            return 2;
        }
    }
    fclose(plan);
    for (role = 0; role < 2; role++)
        if (!load(&fmu[role], role)) return 2;
    rec = calloc(n_column * (size_t)(steps + 1), sizeof *rec);
    if (!rec) return 2;

    for (role = 0; role < 2; role++) {
        fmu[role].c = fmu[role].instantiate(ROLE_NAME[role], fmi2CoSimulation, fmu[role].guid,
                                            fmu[role].resources, &callbacks, fmi2False, fmi2False);
        if (!fmu[role].c) {
            fprintf(stderr, "loop_master: %s: fmi2Instantiate returned NULL\n", ROLE_NAME[role]);
            status = 1;
            goto done;
        }
    }
    {
        Fmu *c = &fmu[0], *p = &fmu[1];
        fmi2Real y[MAX_ITEMS], dy[MAX_ITEMS], u0[MAX_ITEMS], u1[MAX_ITEMS], du[MAX_ITEMS];
        fmi2Integer ones[MAX_ITEMS];
        double stop = t0 + h * (double)steps;
        for (k = 0; k < MAX_ITEMS; k++) ones[k] = 1;
        derivative = derivative && to[1].n > 0;

        /* the order of runner.rs: the plant is set up and initialized first */
        for (role = 1; role >= 0; role--) {
            Fmu *f = &fmu[role];
            CALL(role, "fmi2SetupExperiment",
                 f->setup_experiment(f->c, fmi2False, 0.0, t0, set_stop, set_stop ? stop : 0.0));
            for (k = 0; k < n_start; k++) {
                Start *s = &start[k];
                fmi2Boolean b = s->integer != 0;
                if (s->role != role) continue;
                if (s->type == 'r') CALL(role, "fmi2SetReal", f->set_real(f->c, &s->vr, 1, &s->real));
                if (s->type == 'i') CALL(role, "fmi2SetInteger", f->set_integer(f->c, &s->vr, 1, &s->integer));
                if (s->type == 'b') CALL(role, "fmi2SetBoolean", f->set_boolean(f->c, &s->vr, 1, &b));
            }
            CALL(role, "fmi2EnterInitializationMode", f->enter_initialization_mode(f->c));
            if (role == 1)
                CALL(role, "fmi2ExitInitializationMode", f->exit_initialization_mode(f->c));
        }
        CALL(1, "fmi2GetReal", p->get_real(p->c, to[0].src, to[0].n, y));
        CALL(0, "fmi2SetReal", c->set_real(c->c, to[0].dst, to[0].n, y));
        CALL(0, "fmi2ExitInitializationMode", c->exit_initialization_mode(c->c));

        for (i = 0; i <= steps; i++) {
            double t = t0 + h * (double)i;
            step = i;
            CALL(0, "fmi2SetReal", c->set_real(c->c, to[0].dst, to[0].n, y));
            CALL(0, "fmi2GetReal", c->get_real(c->c, to[1].src, to[1].n, u0));
            for (role = 0; role < 2; role++) {
                /* the controller is recorded after its inputs are set, the plant after its
                   input u0 is set (before its step) */
                if (role == 1) {
                    if (i < steps && ctrl_derivatives) {
                        CALL(1, "fmi2SetReal", p->set_real(p->c, to[1].dst, to[1].n, u0));
                        CALL(1, "fmi2GetRealOutputDerivatives",
                             p->get_output_derivatives(p->c, to[0].src, to[0].n, ones, dy));
                        CALL(0, "fmi2SetRealInputDerivatives",
                             c->set_input_derivatives(c->c, to[0].dst, to[0].n, ones, dy));
                    }
                    if (i < steps) CALL(0, "fmi2DoStep", c->do_step(c->c, t, h, fmi2True));
                    CALL(1, "fmi2SetReal", p->set_real(p->c, to[1].dst, to[1].n, u0));
                    if (i < steps && derivative) {
                        CALL(0, "fmi2GetReal", c->get_real(c->c, to[1].src, to[1].n, u1));
                        for (k = 0; k < to[1].n; k++) du[k] = (u1[k] - u0[k]) / h;
                        CALL(1, "fmi2SetRealInputDerivatives",
                             p->set_input_derivatives(p->c, to[1].dst, to[1].n, ones, du));
                    }
                }
                for (k = 0; k < n_column; k++) {
                    Column *col = &column[k];
                    Fmu *f = &fmu[role];
                    fmi2Real r;
                    fmi2Integer v;
                    if (col->role != role) continue;
                    if (col->type == 'r') {
                        CALL(role, "fmi2GetReal", f->get_real(f->c, &col->vr, 1, &r));
                    } else {
                        if (col->type == 'i') CALL(role, "fmi2GetInteger", f->get_integer(f->c, &col->vr, 1, &v));
                        else CALL(role, "fmi2GetBoolean", f->get_boolean(f->c, &col->vr, 1, &v));
                        r = (double)v;
                    }
                    rec[k * (size_t)(steps + 1) + (size_t)i] = r;
                }
            }
            if (i == steps) break;
            CALL(1, "fmi2DoStep", p->do_step(p->c, t, h, fmi2True));
            CALL(1, "fmi2GetReal", p->get_real(p->c, to[0].src, to[0].n, y));
        }
    }
done:
    for (role = 0; role < 2; role++)
        if (fmu[role].c) {
            fmu[role].terminate(fmu[role].c);
            fmu[role].free_instance(fmu[role].c);
        }
    if (!(out = fopen(argv[2], "wb")) ||
        fwrite(rec, sizeof *rec, n_column * (size_t)(steps + 1), out) != n_column * (size_t)(steps + 1) ||
        fclose(out) != 0) {
        fprintf(stderr, "loop_master: cannot write %s\n", argv[2]);
        return 2;
    }
    free(rec);
    return status;
}
