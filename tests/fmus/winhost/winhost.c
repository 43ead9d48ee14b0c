/* A minimal Windows FMI 2.0 Co-Simulation host, to show that an FMU's binaries/win64 DLL loads
 * and steps on Windows (run under wine by tests/python/test_fmi_layer.py). It declares the few
 * FMI types it needs itself, as a third-party importer would, and takes everything from argv:
 *
 *   winhost.exe DLL GUID RESOURCE_URI STEP N [set VR VALUE]... [get VR]...
 *
 * It instantiates (Co-Simulation), sets the Real start values, initializes, does N steps of
 * STEP seconds, then prints "t=<time>" and one "vr<VR>=<value>" line per get (%.17g) and exits 0;
 * any failed call prints its name and exits 1. The FMU's log goes to stdout. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <windows.h>

typedef void *fmi2Component;
typedef int fmi2Status;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

static void logger(void *env, const char *name, fmi2Status s, const char *cat, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    printf("log [%s] %d %s: ", name ? name : "?", s, cat ? cat : "?");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
}

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef fmi2Status (*Setup)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Plain)(fmi2Component);
typedef fmi2Status (*SetReal)(fmi2Component, const unsigned *, size_t, const double *);
typedef fmi2Status (*GetReal)(fmi2Component, const unsigned *, size_t, double *);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, int);
typedef void (*Free)(fmi2Component);

#define NEED(type, name) type name = (type)(void (*)(void))GetProcAddress(dll, #name); \
    if (!name) { printf("missing %s\n", #name); return 1; }
#define CHECK(call, what) if ((call) != 0) { printf("failed: %s\n", what); return 1; }

int main(int argc, char **argv) {
    if (argc < 6) { printf("usage: winhost DLL GUID RESOURCE_URI STEP N [set VR VALUE]... [get VR]...\n"); return 2; }
    HMODULE dll = LoadLibraryA(argv[1]);
    if (!dll) { printf("LoadLibrary(%s) failed: error %lu\n", argv[1], GetLastError()); return 1; }
    NEED(Instantiate, fmi2Instantiate)
    NEED(Setup, fmi2SetupExperiment)
    NEED(Plain, fmi2EnterInitializationMode)
    NEED(Plain, fmi2ExitInitializationMode)
    NEED(SetReal, fmi2SetReal)
    NEED(GetReal, fmi2GetReal)
    NEED(DoStep, fmi2DoStep)
    NEED(Plain, fmi2Terminate)
    NEED(Free, fmi2FreeInstance)
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("winhost", 1, argv[2], argv[3], &cb, 0, 0);
    if (!c) { printf("failed: fmi2Instantiate returned NULL\n"); return 1; }
    double h = atof(argv[4]);
    int n = atoi(argv[5]);
    CHECK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")
    for (int i = 6; i + 2 < argc; i++) {
        if (strcmp(argv[i], "set") == 0) {
            unsigned vr = (unsigned)strtoul(argv[i + 1], NULL, 10);
            double v = atof(argv[i + 2]);
            CHECK(fmi2SetReal(c, &vr, 1, &v), "fmi2SetReal")
            i += 2;
        }
    }
    CHECK(fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode")
    CHECK(fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode")
    double t = 0.0;
    for (int k = 0; k < n; k++) {
        CHECK(fmi2DoStep(c, t, h, 1), "fmi2DoStep")
        t = (k + 1) * h;
    }
    printf("t=%.17g\n", t);
    for (int i = 6; i + 1 < argc; i++) {
        if (strcmp(argv[i], "set") == 0) { i += 2; continue; }
        if (strcmp(argv[i], "get") == 0) {
            unsigned vr = (unsigned)strtoul(argv[i + 1], NULL, 10);
            double v;
            CHECK(fmi2GetReal(c, &vr, 1, &v), "fmi2GetReal")
            printf("vr%u=%.17g\n", vr, v);
            i += 1;
        }
    }
    CHECK(fmi2Terminate(c), "fmi2Terminate")
    fmi2FreeInstance(c);
    return 0;
}
