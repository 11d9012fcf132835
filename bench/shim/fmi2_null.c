/* No-op FMI 2.0 functions with the standard's signatures, for calibrating the cost of the
 * ctypes call path in bench/python/fmpy_coupled.py (what a Python master pays per call
 * before any FMU code runs). Build: cc -O2 -shared -fPIC -o libfmi2_null.so fmi2_null.c */
#include <stddef.h>
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
int fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v) { return 0; }
int fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) { return 0; }
int fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean b) { return 0; }
int fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference *vr, size_t n,
                                const fmi2Integer *o, const fmi2Real *v) { return 0; }
